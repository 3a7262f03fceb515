# Ray backend on a running cluster (`ray start --head` with RAY_USAGE_STATS_ENABLED=0 set there, or
# a SLURM/Kubernetes-managed one): this run connects as a driver and disconnects at the end; the
# cluster stays up. Its nodes must import `more` (the project installed in the same environment,
# or runtime_env below). address=ray://<head>:10001 goes through the Ray client instead.
defaults:
  - local
  - _self_

address: auto
