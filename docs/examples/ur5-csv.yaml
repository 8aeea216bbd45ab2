# The CSV ur5-measured.csv as a spec file (docs/trajectory-spec.md, kind: csv): a name, the scheme for the
# velocities and accelerations the CSV does not give, and a constant 20 N downward load at the tool flange.
#   dynval validate ur5 --trajectory docs/examples/ur5-csv.yaml --out report
kind: csv
name: ur5-measured
path: ur5-measured.csv        # relative to this file
derivatives: spline           # central (the default), spline or paper-fd
load: {frame: tool0, force: [0.0, 0.0, -20.0]}   # N, world axes, at the origin of frame tool0
