# Trials one after the other in this process (debugging).
kind: serial
workers: 1
address: null
