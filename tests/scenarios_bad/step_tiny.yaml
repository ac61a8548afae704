# What is wrong: one move of a thousandth of a 0.2 m cell is 0.2 mm; a move is at
# least 1 mm.
name: Shuffle
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  step: 0.001  # <- problem
  scans: [{start: [4, 4], heading: 0}]
