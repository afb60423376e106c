# Given to pyswarms as its LOG_CFG (reproduction/per_evaluation.py): an incremental logging
# configuration that changes nothing, in place of pyswarms' default, which makes the root
# logger write every INFO record of the process into report.log in the working directory.
version: 1
incremental: true
