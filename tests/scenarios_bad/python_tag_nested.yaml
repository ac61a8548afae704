# What is wrong: a Python tag hidden deep in the file (it would create the file
# KIT_TAG_WAS_RUN through subprocess); refused, nothing run.
name: Nested tag
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  scans:
    - start: !!python/object/apply:subprocess.call [["touch", "KIT_TAG_WAS_RUN"]]  # <- problem
      heading: 0
