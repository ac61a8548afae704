# What is wrong: the box's material "glas" is not defined (the scenario defines "glass").
name: Unknown material
grid: {cols: 20, rows: 15, cell: 0.2}
materials:
  glass: {critical_angle: 10}
room:
  obstacles:
    - name: box
      rect: {x: 10, y: 5, w: 3, h: 3}
      material: glas  # <- problem
