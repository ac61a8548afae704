# A tiny room for fast end-to-end runs (the test suite and the lessons use it):
# 20 x 15 cells of 0.2 m (4 m x 3 m), one box, one scan.
# Coordinates are in cells, origin at the room's lower-left corner.
name: Tiny room
seed: 0
grid: {cols: 20, rows: 15, cell: 0.2}
room:
  material: smooth
  height: 2.5
  obstacles:
    - {name: box, rect: {x: 11, y: 5, w: 3, h: 4}}
robot:
  step: 1
  safety: 3
  max_time: 600
  scans:
    - {start: [4.5, 4.5], heading: 0}
