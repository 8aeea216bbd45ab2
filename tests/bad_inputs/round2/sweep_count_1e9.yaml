# dynval corpus, round 2: a billion random Fourier draws
robots: [paper-2r]
trajectories:
  - {kind: random-fourier, name: x, seed: 1, count: 1000000000, harmonics: 2, amplitude: 0.5,
     base_frequency: 0.2, duration: 5, samples: 201}
