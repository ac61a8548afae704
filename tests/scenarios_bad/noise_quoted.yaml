# What is wrong: the noise is written in quotes, so it is a string, not a number.
name: Quoted noise
grid: {cols: 20, rows: 15, cell: 0.2}
sensor:
  noise: '1e-2'  # <- problem
robot:
  scans: [{start: [4, 4], heading: 0}]
