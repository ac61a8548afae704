# What is wrong: a critical angle above 90 degrees means nothing.
name: Critical angle
grid: {cols: 20, rows: 15, cell: 0.2}
materials:
  felt: {critical_angle: 120}  # <- problem
