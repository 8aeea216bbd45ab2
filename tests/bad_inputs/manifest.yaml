# The bad-input corpus: one entry per case. tests/test_bad_inputs.py runs `python -m dynval COMMAND` in a
# subprocess for each, in a scratch folder that holds a copy of FILE, a secret.txt / secret.dtd with a
# random token, and a previous dynval report in `out/`, and checks: exit code 2, exactly one line on
# stderr that starts with "dynval: error:" and contains every one of WORDS, no traceback, the token
# nowhere in stdout/stderr, and the scratch folder byte-for-byte as it was (nothing overwritten,
# nothing left behind).
#
# Placeholders in COMMAND: {file} = the copy of FILE, {out} = the folder holding the previous report.
# FILE may be a folder (copied whole) or absent (the case is in the command alone).

# --- URDF: not XML, not UTF-8, not a robot -------------------------------------------------------
- file: malformed_xml.urdf
  case: truncated XML
  command: check-urdf {file}
  words: [malformed_xml.urdf, not well-formed XML]
- file: empty.urdf
  case: an empty file
  command: check-urdf {file}
  words: [empty.urdf, not well-formed XML]
- file: not_utf8.urdf
  case: ISO-8859-1 bytes (well-formed XML, but URDF is UTF-8 and Pinocchio decodes UTF-8)
  command: check-urdf {file}
  words: [not_utf8.urdf, not UTF-8]
- file: not_a_robot.urdf
  case: an SDF file given as a URDF
  command: check-urdf {file}
  words: [root element is <sdf>, not a URDF]
- file: folder_named_like.urdf
  case: a folder given where a URDF file is expected
  command: check-urdf {file}
  words: [folder_named_like.urdf, is not a file]

# --- URDF: masses and inertias -----------------------------------------------------------------
- file: missing_inertial.urdf
  case: a moving link without <inertial>
  command: check-urdf {file}
  words: [link 'link2', joint 'joint_B', no <inertial>]
- file: zero_mass.urdf
  case: mass 0 with a non-zero inertia
  command: check-urdf {file}
  words: [link 'link2', mass must be > 0]
- file: zero_mass_moving_body.urdf
  case: a massless (all-zero) link that moves alone
  command: check-urdf {file}
  words: [link 'link2', has mass 0]
- file: negative_mass.urdf
  case: negative mass
  command: check-urdf {file}
  words: [link 'link2', mass must be > 0, "got -15"]
- file: mass_not_a_number.urdf
  case: a mass that is not a number (Pinocchio would load 0 kg silently)
  command: check-urdf {file}
  words: [link 'link1', mass value='heavy', not a finite decimal number]
- file: nan_inertia.urdf
  case: NaN in an inertia
  command: check-urdf {file}
  words: [link 'link1', izz='nan']
- file: inertia_not_positive_definite.urdf
  case: an inertia matrix that is not positive definite
  command: check-urdf {file}
  words: [link 'link2', not positive definite]
- file: inertia_triangle_inequality.urdf
  case: principal moments that violate the triangle inequality
  command: check-urdf {file}
  words: [link 'link2', triangle inequality]

# --- URDF: numbers at the edge of float64 (checked after the arithmetic that uses them) -----------
- file: axis_norm_overflow.urdf
  case: an axis of 1e200 0 0 whose norm overflows (the zero-axis check passed it; Pinocchio made it 0 0 0)
  command: check-urdf {file}
  words: [joint 'joint_A', norm that overflows]
- file: inertia_overflow.urdf
  case: inertias of 1e308 whose triangle sums overflow to inf (the check passed them)
  command: check-urdf {file}
  words: [link 'link1', "inertia ixx='1e308'", beyond the 1e+18 kg*m^2]
- file: mass_1e308.urdf
  case: a mass of 1e308 kg (the generated Lagrangian held a literal inf, NameError)
  command: check-urdf {file}
  words: [link 'link1', mass 1e+308 kg is beyond the 1e+12 kg]
- file: mass_beyond_1e12.urdf
  case: a mass beyond 1e12 kg
  command: validate {file} --trajectory paper-path --out {out} --force --references rnea
  words: [link 'link2', mass 5e+12 kg is beyond the 1e+12 kg]
- file: denormal_mass.urdf
  case: a subnormal mass (1e-320 kg)
  command: check-urdf {file}
  words: [link 'link2', "mass value='1e-320'", subnormal]
- file: denormal_inertia.urdf
  case: a subnormal inertia (1e-320 kg*m^2)
  command: check-urdf {file}
  words: [link 'link1', "inertia ixx='1e-320'", subnormal]

# --- URDF: sizes (a stated limit, checked before any parser) ----------------------------------------
- file: many_joints
  case: more joints than --max-joints (Pinocchio's parser overflowed its stack, SIGSEGV, at 3,765 joints of a chain)
  command: check-urdf {file}/arm.urdf --max-joints 2
  words: [arm.urdf, refused, 3 joints, more than the 2, --max-joints]

# --- URDF: names and mesh URIs that mislead --------------------------------------------------------
- file: joint_name_forges_a_line.urdf
  case: "a joint name with a line break that printed a forged 'dynval: error:' line on stdout"
  command: check-urdf {file}
  words: ["joint 'joint_B\\ndynval: error: forged line'", control character]
- file: mesh_file_scheme_no_slashes.urdf
  case: a mesh named file:/etc/shadow (a file URI without //, once taken as a relative name)
  command: check-urdf {file}
  words: [refused, "file:/etc/shadow", outside the robot's package folder]

# --- URDF: the kinematic tree ------------------------------------------------------------------
- file: joint_cycle.urdf
  case: a joint cycle
  command: check-urdf {file}
  words: [joint cycle, joint_loop]
- file: two_roots.urdf
  case: two root links
  command: check-urdf {file}
  words: [2 root links, "'stray'"]
- file: two_parents.urdf
  case: a link with two parent joints
  command: check-urdf {file}
  words: [link 'link2', two parent joints, joint_extra]
- file: unknown_link.urdf
  case: a joint to a link that is not declared
  command: check-urdf {file}
  words: [joint 'joint_B', "'link9'", not declared]
- file: duplicate_link.urdf
  case: two links with one name
  command: check-urdf {file}
  words: [link 'link1', declared twice]

# --- URDF: joints ------------------------------------------------------------------------------
- file: floating_base.urdf
  case: a floating base where dynval needs a fixed base
  command: check-urdf {file}
  words: [joint 'world_to_base', floating, fixed-base]
- file: planar_joint.urdf
  case: a planar joint (3 dof)
  command: check-urdf {file}
  words: [joint 'joint_B', planar, fixed-base]
- file: unknown_joint_type.urdf
  case: an unknown joint type
  command: check-urdf {file}
  words: [joint 'joint_B', unknown joint type 'ball']
- file: zero_axis.urdf
  case: a zero joint axis (Pinocchio would accept it)
  command: check-urdf {file}
  words: [joint 'joint_A', axis is the zero vector]
- file: inverted_limits.urdf
  case: lower limit above upper limit
  command: check-urdf {file}
  words: [joint 'joint_A', "lower 1 > upper -1"]
- file: missing_limit.urdf
  case: a revolute joint without <limit> (urdfdom would print three lines of C++ errors)
  command: check-urdf {file}
  words: [joint 'joint_A', needs a <limit>]

# --- URDF: mesh paths (meshes are never loaded; these are refused) ----------------------------
- file: mesh_escapes_package.urdf
  case: a package:// mesh path that climbs out of its package
  command: check-urdf {file}
  words: [refused, link 'link2', climbs out of package]
- file: mesh_file_uri_outside.urdf
  case: a file:// mesh path outside the robot's package folder
  command: check-urdf {file}
  words: [refused, "file:///etc/passwd", outside the robot's package folder]
- file: mesh_relative_escape.urdf
  case: a relative mesh path outside the robot's package folder
  command: check-urdf {file}
  words: [refused, outside the robot's package folder]

# --- hostile XML: never expanded, never read (with an output folder and --force) --------------
- file: xxe_external_entity.urdf
  case: XXE, an external entity that reads secret.txt
  command: paper --urdf {file} --out {out} --force --methods kinetostatics --references rnea
  words: [xxe_external_entity.urdf, refused, DTD or entities]
- file: xxe_file_uri_entity.urdf
  case: XXE by file:// URI
  command: check-urdf {file}
  words: [refused, DTD or entities]
- file: xxe_parameter_entity.urdf
  case: XXE by a parameter entity in the DTD
  command: paper --urdf {file} --out {out} --force --methods kinetostatics --references rnea
  words: [refused, DTD or entities]
- file: xxe_external_dtd.urdf
  case: an external DTD read from disk
  command: check-urdf {file}
  words: [refused, DTD or entities]
- file: billion_laughs.urdf
  case: entity expansion, "billion laughs" (3 GB if expanded)
  command: paper --urdf {file} --out {out} --force --methods kinetostatics --references rnea
  words: [billion_laughs.urdf, refused, DTD or entities]
- file: quadratic_blowup.urdf
  case: quadratic blow-up (one large entity referenced many times)
  command: check-urdf {file}
  words: [refused, DTD or entities]

# --- output folders ----------------------------------------------------------------------------
- file: output_is_a_file.txt
  case: an output path that is a file
  command: paper --out {file} --methods kinetostatics --references rnea
  words: [output_is_a_file.txt, not a folder]
- file: output_foreign_folder
  case: an output folder that dynval did not write (even with --force)
  command: paper --out {file} --force --methods kinetostatics --references rnea
  words: [not a dynval report, refusing to overwrite]
- file: output_fake_report
  case: an output folder whose metrics.json is another tool's
  command: paper --out {file} --force --methods kinetostatics --references rnea
  words: [not a dynval report]
- file: output_report_plus_foreign
  case: a report folder that also holds a file dynval did not write (even with --force)
  command: paper --out {file} --force --methods kinetostatics --references rnea
  words: ["'thesis.tex'", dynval did not write]
- case: an existing report, replaced only with --force
  command: paper --out {out} --methods kinetostatics --references rnea
  words: [holds a report already, --force]
- file: deep_nesting.urdf
  case: 3000 nested elements (lxml and TinyXML2 have depth limits that fail in odd ways)
  command: check-urdf {file}
  words: [deep_nesting.urdf, refused, nested more than 64 levels]

# --- trajectories (dynval validate ROBOT --trajectory FILE) -------------------------------------
- file: traj_nan.csv
  case: NaN in a CSV trajectory
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [traj_nan.csv, "'joint_A'", not finite, k = 6]
- file: traj_inf.csv
  case: inf in a CSV trajectory
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [traj_inf.csv, "'joint_B'", not finite, k = 3]
- file: traj_fourier_nan.json
  case: NaN in a JSON spec (not JSON at all)
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [NaN, not a number JSON allows]
- file: traj_time_not_increasing.csv
  case: time not strictly increasing
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [t is not strictly increasing, k = 5]
- file: traj_missing_joint.csv
  case: a joint of the robot missing from a CSV
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [joint 'joint_B' is missing]
- file: traj_quintic_missing_joint.yaml
  case: a joint missing from a quintic spec's start
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [start, joint 'joint_B' is missing]
- file: traj_unknown_joint.csv
  case: a column for a joint the robot does not have
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [unknown joint 'joint_Z']
- file: traj_too_few_samples.csv
  case: too few samples for the differencing scheme (2 rows)
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [traj_too_few_samples.csv, at least three samples, got 2]
- file: traj_quintic_too_few_samples.json
  case: a spec with 2 samples
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [at least three samples, got 2]
- file: traj_joint_limit.csv
  case: positions beyond the URDF joint limits
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [joint 'joint_A', URDF position limits, k = 7, --allow-limits]
- file: traj_quintic_beyond_limits.yaml
  case: a quintic whose goal is beyond a joint limit
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [joint 'joint_A', URDF position limits, --allow-limits]
- file: traj_negative_duration.json
  case: a negative duration
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [duration must be positive]
- file: traj_unknown_kind.yaml
  case: an unknown spec kind
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [unknown kind 'spline-through-points']
- file: traj_not_utf8.csv
  case: a CSV that is not UTF-8
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [traj_not_utf8.csv, not UTF-8]
- file: traj_deep_nesting.json
  case: JSON nested 50000 levels deep (Python's parser would raise RecursionError)
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [traj_deep_nesting.json, refused, nested too deeply]
- file: yaml_python_object.yaml
  case: a YAML python/object tag that would run a shell command under an unsafe loader
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [yaml_python_object.yaml, not valid YAML, python/object]
- file: yaml_alias_bomb.yaml
  case: a YAML alias bomb (4e8 values if expanded; hung dynval before the size check)
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [yaml_alias_bomb.yaml, refused, once YAML aliases are expanded]
- file: yaml_recursive_alias.yaml
  case: a YAML alias inside its own anchor (a list that contains itself)
  command: validate paper-2r --trajectory {file} --out {out} --force --methods kinetostatics --references rnea
  words: [yaml_recursive_alias.yaml, refused, refers to itself]
- case: the paper's path on an arm that is not the paper's 2R arm
  command: validate ur5 --trajectory paper-path --out {out} --force --methods kinetostatics --references rnea
  words: [paper-path, planar 2R arm]

# --- closure files (the 6R2T arm) ----------------------------------------------------------------
- file: closures_unknown_frame.yaml
  case: a closure naming a frame the URDF does not have
  command: validate paper-6r2t --closures {file} --trajectory paper-path --out {out} --force --methods method1-4 --references constraint
  words: [closures_unknown_frame.yaml, pin_D, unknown frame 'D_prime']
- file: closures_cannot_be_met.yaml
  case: a closure that cannot be met at the start pose
  command: validate paper-6r2t --closures {file} --trajectory paper-path --out {out} --force --methods method1-4 --references constraint
  words: [loop closure 'pin_CD' cannot be met, k = 0, residual]
