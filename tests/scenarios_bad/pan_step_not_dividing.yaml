# What is wrong: a pan step of 7 degrees cannot point the sensor at 90 degrees.
name: Odd pan step
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  pan_step: 7  # <- problem
  scans: [{start: [4, 4], heading: 0}]
