// Jobs (pure). A job is what GET /jobs and GET /jobs/{id} serve (service/schemas.py JobOut).

/** Run time of a job [s]: the service's elapsed_s, else finished - started, else (running)
 * now - started; null before it starts. */
export function jobDuration(job, now = Date.now()) {
  if (job.elapsed_s !== undefined && job.elapsed_s !== null) return job.elapsed_s;
  const s = job.started_at ? new Date(job.started_at).getTime() : null;
  const f = job.finished_at ? new Date(job.finished_at).getTime() : null;
  if (s && f) return (f - s) / 1000;
  if (s && job.status === 'running') return (now - s) / 1000;
  return null;
}

/** A job still to finish: queued or running. */
export function isActive(job) { return ['held', 'queued', 'running'].includes(job.status); }
