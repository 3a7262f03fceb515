# Ray backend (executor=ray, more.infra.fanout.RayConfig): a local Ray instance started for the run with
# `workers` CPUs and shut down after it. Ray's usage statistics are off (the code sets
# RAY_USAGE_STATS_ENABLED=0 before ray.init, no dashboard). ray=cluster joins a running cluster.
address: null        # null: start a local instance; auto | ray://<head>:10001: join a running cluster
num_cpus: 1          # CPUs each worker actor reserves
log_to_driver: false # workers' stdout/stderr (PyBullet, tqdm) stay out of this run's output
runtime_env: null    # e.g. {working_dir: .} when the cluster's nodes lack the project
namespace: null
