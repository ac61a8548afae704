# What is wrong: in an L-shaped room, a wall's corners are all inside the room but
# the wall runs across the missing quarter (outside the room).
name: Wall across the notch
grid: {cols: 20, rows: 20, cell: 0.2}
room:
  boundary: [[0, 0], [20, 0], [20, 10], [10, 10], [10, 20], [0, 20]]
  obstacles:
    - name: wall
      polygon: [[5, 15], [6, 15], [15, 5], [14, 5]]  # <- problem
robot:
  scans: [{start: [3, 3], heading: 0}]
