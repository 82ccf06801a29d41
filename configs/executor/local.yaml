# Trials spread over the local cores (a process pool; 0 = all cores).
kind: local
workers: 0
address: null
