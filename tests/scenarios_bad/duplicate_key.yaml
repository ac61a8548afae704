# What is wrong: the section "robot" is given twice; YAML would keep the last only.
name: Duplicate key
grid: {cols: 20, rows: 15, cell: 0.2}
robot: {scans: [{start: [4, 4], heading: 0}]}
robot: {scans: [{start: [5, 5], heading: 0}]}  # <- problem
