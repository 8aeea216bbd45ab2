# dynval corpus, round 2: a csv spec whose path names a folder (was blamed on an empty name)
kind: csv
path: .
