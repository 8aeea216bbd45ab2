"""Checks of a user's own data against the exact dynamics: a recorded torque log (:mod:`.log`, ``dynval check-log``)
and two parameter sets of one arm side by side (:mod:`.diff`, ``dynval diff``). Each builds on the study
pipeline (samples, references, rows, the report folder) and adds what its question needs."""
