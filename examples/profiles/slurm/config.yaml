# Snakemake profile for a Slurm cluster (Snakemake 7.19 or later: its built-in --slurm executor).
# Every rule becomes one sbatch job with the rule's threads (--cpus-per-task), mem_mb (--mem)
# and runtime (minutes, --time) from examples/Snakefile. Set your partition and account below
# (or on the command line, --default-resources slurm_partition=... slurm_account=...).
#
#   snakemake -s examples/Snakefile --profile examples/profiles/slurm \
#       --config capture=/data/capture tools=/opt/hdr3d/bin -n     # dry run: what would be sent
#
# The tools and the capture must be on a file system every node sees.
slurm: true
jobs: 64                      # jobs queued or running at once
latency-wait: 60              # seconds to wait for outputs to appear on a shared file system
rerun-incomplete: true
printshellcmds: true
keep-going: true              # a failed group does not stop the other groups
default-resources:
  - slurm_partition=main      # your cluster's partition
  - mem_mb=1000
  - runtime=10
