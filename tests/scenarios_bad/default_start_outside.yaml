# What is wrong: no scans are given, and the paper's default start (10.5, 10.5)
# is outside this 8 x 8 room.
name: Small room, default start
grid: {cols: 8, rows: 8, cell: 0.2}
robot: {step: 1, safety: 2}  # <- problem
