// The job panel of the training and evaluation pages: follow one job live over server-sent
// events (title, progress bar, status, log, cancel) and list the page's jobs as rows.

import { $, row, say } from "/static/lib/dom.js";
import { getJSON, postJSON } from "/static/lib/http.js";

/** Whether a job may still change: queued or running. */
export const active = (job) => ["queued", "running"].includes(job.status);

/**
 * The panel with #job-title, #bar, #job-status, #cancel, #log and the #jobs table body.
 *
 * keep(job): which jobs the page lists; title(job), status(job): its heading and status line;
 * cells(job): one row's values; onJob(job): each job update, after the panel shows it;
 * onEvent(e): each progress event; onStart(): a job is about to be followed; onEnd(job): the
 * followed job has finished.
 */
export function jobPanel({ keep, title, status, cells, onJob, onEvent, onStart, onEnd }) {
  let source = null;
  let followed = null;

  function show(job) {
    $("job-title").textContent = title(job);
    $("bar").style.width = `${Math.round(100 * job.progress)}%`;
    $("job-status").textContent = status(job);
    $("cancel").hidden = !active(job);
    if (onJob) onJob(job);
  }

  function follow(jobId) {
    if (source) source.close();
    followed = jobId;
    if (onStart) onStart();
    $("log").textContent = "";
    source = new EventSource(`/api/jobs/${jobId}/events`);
    source.addEventListener("progress", (ev) => {
      const e = JSON.parse(ev.data);
      if (e.log) $("log").textContent += `[${e.t.toFixed(1)} s] ${e.log}\n`;
      if (onEvent) onEvent(e);
    });
    source.addEventListener("job", (ev) => {
      const job = JSON.parse(ev.data);
      show(job);
      if (!active(job)) { source.close(); if (onEnd) onEnd(job); }
    });
  }

  async function load() {
    const jobs = (await getJSON("/api/jobs")).filter(keep);
    $("jobs").innerHTML = "";
    for (const j of jobs) {
      const tr = row(cells(j));
      tr.style.cursor = "pointer";
      tr.onclick = () => follow(j.id);
      $("jobs").appendChild(tr);
    }
    return jobs;
  }

  $("cancel").addEventListener("click", async () => {
    try { await postJSON(`/api/jobs/${followed}/cancel`); } catch (err) { say(err.message); }
  });
  return { follow, load };
}
