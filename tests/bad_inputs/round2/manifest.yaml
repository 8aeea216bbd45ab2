# The second bad-input corpus (issue 17): one entry per case. tests/test_bad_inputs_round2.py runs each as
# `python -W error -m dynval COMMAND` in a subprocess, in a scratch folder holding a copy of FILE (if any),
# a secret.txt with a random token, a previous dynval report in `out/`, and what SETUP makes there (things
# git cannot hold or that are too big to keep: FIFOs, sparse files, a planted cache entry). Every case gets
# its own lagrange cache and signing key outside the scratch folder, unless ENV says otherwise.
#
# exit 2 (the default): exactly one stderr line "dynval: error: ..." holding every one of WORDS, no
#   traceback, the token nowhere, the scratch folder byte for byte as it was.
# exit 0 (valid input): nothing on stderr but "dynval: warning: ..." lines, WORDS in stderr, no token.
# Never exit 1, 139, a hang (a timeout of TIMEOUT s, default 120) or a Python warning (-W error).
#
# Placeholders: {file} the copy of FILE, {out} the previous report, {new} a folder that does not exist yet,
# {scratch} the scratch folder. CWD: the folder the command runs in (relative to the scratch folder).
# CLASS: the class of issue 17 the case belongs to.

# --- 1: the lagrange cache runs no code it did not write ----------------------------------------------
- case: a planted cache entry with the right key and sha256 whose code writes a marker
  class: 1
  setup: planted-cache
  command: compare paper-2r --trajectory paper-path --out {new} --no-figures --mujoco off
  exit: 0
  words: ["dynval: warning: lagrange cache:", "not signed with this user's key", "not executed"]
- case: a FIFO as the cache entry
  class: 1
  setup: fifo-cache
  command: compare paper-2r --trajectory paper-path --out {new} --no-figures --mujoco off
  exit: 0
  words: [is not a regular file, not executed]
- case: an empty HOME
  class: 1
  env: {HOME: "", DYNVAL_CACHE: null, XDG_CONFIG_HOME: null, XDG_CACHE_HOME: null}
  command: compare paper-2r --trajectory paper-path --out {new} --no-figures --mujoco off
  exit: 0
  words: [lagrange cache, HOME is empty]
- case: an unknown ~user in DYNVAL_CACHE
  class: 1
  env: {DYNVAL_CACHE: "~no_such_user_dynval/cache"}
  command: compare paper-2r --trajectory paper-path --out {new} --no-figures --mujoco off
  exit: 0
  words: ["DYNVAL_CACHE='~no_such_user_dynval/cache'", "no user 'no_such_user_dynval'"]

# --- 2: --force replaces only what dynval wrote -----------------------------------------------------------
- case: a user's file in the previous report's figures/
  class: 2
  setup: notes-in-figures
  command: paper --out {out} --force --methods kinetostatics --references rnea --no-figures
  words: ["'figures/thesis-notes.txt', which dynval did not write", nothing was deleted]

- case: a user's file in a sweep folder's figures/ (deleted by the rerun before)
  class: 2
  setup: sweep-notes-in-figures
  command: sweep spec.yaml --out sw --workers 1 --no-figures
  words: ["'figures/thesis-notes.txt', which dynval did not write", nothing was deleted]

# --- 3: numbers at the edge of float64 --------------------------------------------------------------------
- case: "--gravity 1e308,0,0"
  class: 3
  command: validate paper-2r --trajectory paper-path --gravity 1e308,0,0 --out {new} --references rnea
  words: [gravity, 1e+308 m/s^2, beyond]
- case: "--load C:1e308,0,0"
  class: 3
  command: validate paper-2r --trajectory paper-path --load C:1e308,0,0 --out {new} --references rnea
  words: [load force at 'C', 1e+308 N, beyond]
- case: "--rt 1e308"
  class: 3
  command: paper --rt 1e308 --out {new} --methods kinetostatics --references rnea
  words: [--rt, 1e+308 N, beyond]
- case: "--servo-omega-n 1e308"
  class: 3
  command: paper --servo-omega-n 1e308 --out {new} --methods kinetostatics --references aba-servo
  words: [servo loop rate, 1e+308 rad/s, beyond]
- file: duration_1e308.yaml
  case: a spec duration of 1e308 s
  class: 3
  command: validate paper-2r --trajectory {file} --out {new} --references rnea
  words: [duration, 1e+308 s, beyond]
- file: times_1e300.csv
  case: CSV times of 1e300 s
  class: 3
  command: validate paper-2r --trajectory {file} --out {new} --references rnea
  words: [times_1e300.csv, t = 1e+300 s at k = 1, beyond]
- file: sweep_range_overflows.yaml
  case: a sweep range from -1.7e308 to 1.7e308 (reported a nan it never wrote)
  class: 3
  command: sweep {file} --out {new}
  words: ["trajectories[0]", duration must be positive, got -1.7e+308]
- file: stretched_start.yaml
  case: "a valid quintic from the 2R arm's stretched pose (method 1's premise: LinAlgError before)"
  class: 3
  command: validate paper-2r --trajectory {file} --out {new} --no-figures --methods method1 --references premise,rnea
  exit: 0
  words: []
- file: csv_pause.csv
  case: a log in which the arm pauses (method 1's premise refused the whole study)
  class: 3
  command: validate paper-2r --trajectory {file} --out {new} --no-figures --methods method1,method2 --references premise,rnea
  exit: 0
  words: []
- case: "--rt -inf (argparse took it for an option, as -1e3 before)"
  class: 8
  command: paper --rt -inf --out {new} --methods kinetostatics --references rnea --no-figures
  words: ["--rt must be finite, got '-inf'"]
- file: sweep_lognormal_sigma.yaml
  case: "a sweep's lognormal sigma of 1e3 (YAML 1.1 read it as a string; as a number its draws overflowed)"
  class: 3
  command: sweep {file} --out {new}
  words: ["perturbations[0].mass.sigma: 1000 is beyond the 10"]
- file: sweep_gravity_1e308.yaml
  case: a sweep setting gravity of 1e308 m/s^2 (each case failed on it instead)
  class: 3
  command: sweep {file} --out {new}
  words: ["settings.gravity[0]: 1e+308 m/s^2 is beyond"]
- case: "--rt -1e3 (argparse took it for an option)"
  class: 8
  command: paper --rt -1e3 --out {new} --methods kinetostatics --references rnea --no-figures
  exit: 0
  words: []

# --- 4: sizes, checked before any work ---------------------------------------------------------------------
- case: "a 201-joint chain (Pinocchio's Data grows as the cube of the joints: a 1,000-joint chain's study was OOM-killed)"
  class: 4
  setup: chains
  command: validate chain201.urdf --trajectory q41.json --out {new} --references rnea
  words: [chain201.urdf, "201 joints, more than the 200", --max-joints]
- case: "a 41-joint chain's compare: the symbolic Lagrangian is not derived (110 s, 1.8 GB at 60 joints), the others agree"
  class: 4
  setup: chains
  command: compare chain41.urdf --trajectory q41.json --out {new} --no-figures --mujoco off
  exit: 0
  words: []
- file: samples_1e12.json
  case: samples 1e12 in a spec
  class: 4
  command: validate paper-2r --trajectory {file} --out {new} --references rnea
  words: ["1,000,000,000,000 samples", "limit of 1,000,000", --max-samples]
- case: 90,000 Fourier harmonics
  class: 4
  setup: harmonics-90000
  command: validate paper-2r --trajectory fourier.json --out {new} --references rnea
  words: ["90,000 harmonics", "limit of 1,000", --max-harmonics]
- case: a CSV with more rows than --max-samples allows (5,000 rows, limit 1,000)
  class: 4
  setup: csv-5000-rows
  command: validate paper-2r --trajectory rows.csv --out {new} --references rnea --max-samples 1000
  words: [rows.csv, "more than 1,000 rows", --max-samples]
- file: sweep_grid_1e8.yaml
  case: a sweep grid of 1e8 points
  class: 4
  command: sweep {file} --out {new}
  words: ["100,000,000 cases", --max-cases]
- file: sweep_count_1e9.yaml
  case: "count: 1e9 random draws"
  class: 4
  command: sweep {file} --out {new}
  words: [count, "1,000,000,000 cases", --max-cases]

- case: "an open-loop replay beyond --max-evaluations (a 1e10 s quintic's replay ran for hours)"
  class: 4
  command: validate paper-2r --trajectory paper-path --references aba-replay --max-evaluations 100 --out {new} --no-figures
  exit: 0
  words: []

# --- 5: the closure file goes through the guarded reader ----------------------------------------------------
- file: closures_alias_bomb.yaml
  case: an alias bomb as the closure file
  class: 5
  command: validate paper-6r2t --closures {file} --trajectory paper-path --out {new} --references constraint
  words: [closures_alias_bomb.yaml, refused, values once YAML aliases are expanded]
- case: a FIFO as the closure file
  class: 5
  setup: fifo-closures
  command: validate paper-6r2t --closures pipe.yaml --trajectory paper-path --out {new} --references constraint
  words: [pipe.yaml, not a regular file]
- case: /dev/zero as the closure file
  class: 5
  command: validate paper-6r2t --closures /dev/zero --trajectory paper-path --out {new} --references constraint
  words: [zero, "closure file is a .json, .yaml or .yml file"]
- case: a 30 MB closure file
  class: 5
  setup: closures-30mb
  command: validate paper-6r2t --closures big.yaml --trajectory paper-path --out {new} --references constraint
  words: [big.yaml, larger than 4194304 bytes]

# --- 7: dynval's own earlier outputs, recognised without parsing them -------------------------------------
- case: a metrics.json nested 200,000 deep
  class: 7
  setup: deep-metrics
  command: paper --out deep --force --methods kinetostatics --references rnea --no-figures
  words: [deep, is not a dynval report]
- case: a 20 GB sparse metrics.json
  class: 7
  setup: sparse-metrics
  command: paper --out sparse --force --methods kinetostatics --references rnea --no-figures
  words: [sparse, is not a dynval report]

- file: sweep_three_cases.yaml
  case: "a sweep folder whose results are nested 200,000 deep, a FIFO and a 20 GB sparse file"
  class: 7
  setup: sweep-bad-results
  command: sweep {file} --out sw --workers 1 --no-figures
  exit: 0
  words: []
  timeout: 180
- case: a FIFO as a sweep folder's sweep.json
  class: 7
  setup: sweep-fifo-marker
  command: sweep spec.yaml --out sw --workers 1 --no-figures
  words: [folder sw is not a dynval sweep folder, "sweep.json missing or not dynval's"]

- file: sweep_csv_trajectory.yaml
  case: a sweep's CSV trajectory that is a 20 GB sparse file (hashed whole for the case key)
  class: 7
  setup: sparse-csv
  command: sweep {file} --out {new}
  words: [big.csv, larger than 67108864 bytes]

# --- 8: messages that said something else ---------------------------------------------------------------
- file: sweep_closures_fifo.yaml
  case: a sweep robot's closure file that is a FIFO (said not to exist)
  class: 8
  setup: fifo-loop
  command: sweep {file} --out {new}
  words: ["closures file 'loop.yaml' is a FIFO, not a regular file"]
- case: a FIFO as the trajectory
  class: 8
  setup: fifo-trajectory
  command: validate paper-2r --trajectory pipe.csv --out {new} --references rnea
  words: [pipe.csv, is not a regular file]
- file: csv_path_is_a_folder.yaml
  case: a csv spec whose path is a folder
  class: 8
  command: validate paper-2r --trajectory {file} --out {new} --references rnea
  words: [path '.', names a folder]
- file: time_repeated.csv
  case: a repeated CSV time (printed np.float64(0.02))
  class: 8
  command: validate paper-2r --trajectory {file} --out {new} --references rnea
  words: [not strictly increasing at k = 2, "t = 0.02 then 0.02"]
- case: a CSV cell holding a secret (echoed in the error before)
  class: 8
  setup: secret-cell
  command: validate paper-2r --trajectory cell.csv --out {new} --references rnea
  words: [cell.csv, column 'joint_A' at k = 1 is not a number]
- case: "--out . inside a previous report (dynval's own temporary folder was called foreign, after all the work)"
  class: 8
  cwd: out
  command: paper --out . --force --methods kinetostatics --references rnea
  words: [output . is the current folder]
- case: "--out newsub/.. inside a previous report (left newsub behind)"
  class: 8
  cwd: out
  command: paper --out newsub/.. --force --methods kinetostatics --references rnea
  words: [output newsub/.. is the current folder]
