# What is wrong: a YAML tag that would construct a Python object and run a shell
# command (it would create the file KIT_TAG_WAS_RUN).  It must be refused, and
# nothing run.
name: !!python/object/apply:os.system ["touch KIT_TAG_WAS_RUN"]  # <- problem
grid: {cols: 20, rows: 15, cell: 0.2}
