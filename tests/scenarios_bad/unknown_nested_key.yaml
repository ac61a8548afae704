# What is wrong: a scan's "heading" is misspelt "headng".
name: Unknown nested key
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  scans:
    - start: [4.5, 4.5]
      headng: 90  # <- problem
