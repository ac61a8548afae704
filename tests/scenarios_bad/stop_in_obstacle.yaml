# What is wrong: the stop point is inside the pillar.
name: Stop in a pillar
grid: {cols: 20, rows: 15, cell: 0.2}
room:
  obstacles:
    - {name: pillar, circle: {center: [15, 10], radius: 2}}
robot:
  scans: [{start: [4, 4], heading: 0}]
  stop: [15, 10]  # <- problem
