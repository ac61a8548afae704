# What is wrong: a corner of the room lies outside the 20 x 15 grid.
name: Room beyond the grid
grid: {cols: 20, rows: 15, cell: 0.2}
room:
  boundary:
    - [0, 0]
    - [25, 0]  # <- problem
    - [20, 15]
    - [0, 15]
