# A 2 s excitation of both joints (kind fourier: see the trajectory spec); the user's model is fed its exact
# derivatives.
kind: fourier
name: two-link-swing
duration: 2.0
samples: 201
base_frequency: 0.5
offset: {shoulder: 0.3, elbow: 0.8}
a: {shoulder: [1.2, -0.4], elbow: [-0.9, 0.6]}
b: {shoulder: [0.3], elbow: [0.5, 0.2]}
