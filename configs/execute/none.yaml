# @package _global_
# Judge plans only (the paper's verdict): no physics execution; the records' executed columns
# (exec_success, slip_m, ...) stay missing and the tables show planned success alone.
execute: null
