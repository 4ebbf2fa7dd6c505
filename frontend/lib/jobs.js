// The job panel of the training and evaluation pages: follow one job live over server-sent
// events (title, progress bar, status, log, cancel) and list the page's jobs as rows, each row
// kept current while its job runs.

import { $, emptyRow, row, say } from "/static/lib/dom.js";
import { getJSON, postJSON } from "/static/lib/http.js";

/** Whether a job may still change: queued or running. */
export const active = (job) => ["queued", "running"].includes(job.status);

/** Seconds as the pages write a time left: "40 s", "3 min"; "–" when unknown. */
export function fmtTime(s) {
  if (s === null || s === undefined) return "–";
  return s > 90 ? `${Math.round(s / 60)} min` : `${Math.round(s)} s`;
}

/** A job's progress as a table cell: "15% · 40 s left" while it runs, "100%" once done. */
export function progressText(job) {
  const pct = `${Math.round(100 * job.progress)}%`;
  return active(job) && job.eta_s !== null && job.eta_s !== undefined ? `${pct} · ${fmtTime(job.eta_s)} left` : pct;
}

const REFRESH_MS = 3000;  // the job list is reloaded this often while one of its jobs is active

/**
 * The panel with #job-title, #bar, #job-status, #cancel, #log and the #jobs table body.
 *
 * keep(job): which jobs the page lists; title(job), status(job): its heading and status line;
 * cells(job): one row's values; empty: what the table says while it lists no job;
 * onJob(job): each job update, after the panel shows it; onEvent(e): each progress event;
 * onStart(job id): a job is about to be followed; onEnd(job): the followed job has finished.
 */
export function jobPanel({ keep, title, status, cells, empty, onJob, onEvent, onStart, onEnd }) {
  let source = null;
  let followed = null;
  let timer = null;

  function fillRow(tr, job) {
    tr.replaceChildren(...row(cells(job)).children);
    tr.classList.toggle("current", job.id === followed);
  }

  function show(job) {
    $("job-title").textContent = title(job);
    $("bar").style.width = `${Math.round(100 * job.progress)}%`;
    $("job-status").textContent = status(job);
    $("cancel").hidden = !active(job);
    const tr = document.querySelector(`#jobs tr[data-job="${job.id}"]`);
    if (tr) fillRow(tr, job);
    if (onJob) onJob(job);
  }

  function follow(jobId) {
    if (source) source.close();
    followed = jobId;
    for (const tr of document.querySelectorAll("#jobs tr")) tr.classList.toggle("current", Number(tr.dataset.job) === jobId);
    if (onStart) onStart(jobId);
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
    clearTimeout(timer);
    const jobs = (await getJSON("/api/jobs")).filter(keep);
    $("jobs").innerHTML = "";
    for (const j of jobs) {
      const tr = document.createElement("tr");
      tr.dataset.job = j.id;
      fillRow(tr, j);
      tr.style.cursor = "pointer";
      tr.onclick = () => follow(j.id);
      $("jobs").appendChild(tr);
    }
    if (!jobs.length && empty) emptyRow($("jobs"), empty);
    if (jobs.some(active)) timer = setTimeout(() => load().catch((err) => say(err.message)), REFRESH_MS);
    return jobs;
  }

  $("cancel").addEventListener("click", async () => {
    try { await postJSON(`/api/jobs/${followed}/cancel`); } catch (err) { say(err.message); }
  });
  return { follow, load, current: () => followed };
}
