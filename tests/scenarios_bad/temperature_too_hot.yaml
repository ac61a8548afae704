# What is wrong: air at 300 degrees Celsius; a rig works between -50 and 70 degC.
name: Oven
grid: {cols: 20, rows: 15, cell: 0.2}
sensor:
  temperature: 300  # <- problem
robot:
  scans: [{start: [4, 4], heading: 0}]
