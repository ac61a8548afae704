# What is wrong: the module exists but has no such class.
name: Missing world class
world: kit.world:NoSuchWorld  # <- problem
grid: {cols: 20, rows: 15, cell: 0.2}
