# What is wrong: the room's boundary crosses itself.
name: Twisted room
grid: {cols: 20, rows: 15, cell: 0.2}
room:
  boundary: [[0, 0], [20, 15], [20, 0], [0, 15]]  # <- problem
