//! Running a sweep: one shard evaluated in resumable parts into the Parquet dataset, its
//! scale-out as a Slurm job array, and the throughput benchmark of the evaluators.

pub mod bench;
pub(crate) mod run;
pub(crate) mod slurm;
