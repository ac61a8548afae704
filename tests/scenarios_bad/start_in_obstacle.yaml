# What is wrong: the first scan starts inside the box.
name: Start in a box
grid: {cols: 20, rows: 15, cell: 0.2}
room:
  obstacles:
    - {name: box, rect: {x: 10, y: 5, w: 4, h: 4}}
robot:
  scans:
    - {start: [4, 4], heading: 0}
    - {start: [12, 7], heading: 0}  # <- problem
