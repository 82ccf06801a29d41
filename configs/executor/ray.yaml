# Trials on a Ray cluster: address null starts a local Ray; "auto" or "ray://host:10001" joins one.
kind: ray
workers: 0
address: null
