# What is wrong: the box sticks out of the room through the right wall.
name: Box through the wall
grid: {cols: 20, rows: 15, cell: 0.2}
room:
  obstacles:
    - name: box
      rect: {x: 18, y: 5, w: 4, h: 2}  # <- problem
