// Result view of one job: live progress while it runs, then summary cards, force and channel
// histories, envelopes along the track with section bands and limit lines, the irregularity and
// defects on the track axis, the checks table and the CSV exports. The page assembles
// components/result/*; the lists it needs (quantities, levels) come from the service.
import { api, items } from '../api.js';
import {
  add, el, clear, fmtTime, fmtDuration, statusBadge, progressBar, updateProgressBar,
  errorBox, reloadRoute, loading, toast, downloadJson, downloadText, downloadBlob, jobsActive, levelBadge,
} from '../ui.js';
import { can } from '../auth.js';
import { worstBySection } from '../state/checks.js';
import { envelopesCsv, checksCsv } from '../state/csv.js';
import { jobDuration, isActive, expectedTime } from '../state/jobs.js';
import { purge } from '../components/plots.js';
import { notAssessedNote } from '../components/badges.js';
import { checksPanel } from '../components/checksTable.js';
import { jobAlertList } from '../components/alertsTable.js';
import { summaryCards, sectionsPanel, runPanel } from '../components/result/summary.js';
import { loadHistories } from '../components/result/histories.js';
import { loadEnvelopes } from '../components/result/envelopes.js';
import { drawTrack } from '../components/result/trackInputs.js';
import { quantitiesOrEmpty } from '../catalog.js';

export async function render(main, params) {
  const id = params.id;
  let stopped = false;
  let timer = null;
  const plots = [];
  const { quantities, outputs } = await quantitiesOrEmpty();

  main.appendChild(loading(`Loading job ${id}…`));
  let job;
  try {
    job = await api.job(id);
  } catch (err) {
    clear(main);
    main.appendChild(errorBox(err, err.status === 404 ? `Job ${id} does not exist` : `Could not load job ${id}`, err.status === 404 ? null : reloadRoute));
    main.appendChild(el('p', el('a', { href: '#/jobs' }, '‹ Back to the jobs list')));
    return null;
  }
  clear(main);

  const headStatus = el('span', { id: 'job-status', 'data-testid': 'job-status' }, statusBadge(job.status));
  const prog = progressBar(job.progress, job.status, 'job-progress');
  prog.id = 'job-progress';
  const meta = el('dl.kv.kv-3', { id: 'job-meta' });
  const actions = el('div.actions');
  main.appendChild(el('div.page-head',
    el('div', el('div.small', el('a', { href: '#/jobs' }, '‹ Jobs')),
      el('h1', { 'data-testid': 'job-title' }, `Job ${job.id}`, job.label ? ` — ${job.label}` : ''),
      el('div.row', headStatus, el('div', { style: { width: '260px', maxWidth: '100%' } }, prog))),
    actions));
  const statusPanel = el('div', { id: 'status-panel' });
  const body = el('div', { id: 'result-body' });
  add(main, el('div.panel', meta), statusPanel, body);

  function drawMeta(j) {
    clear(meta);
    const est = expectedTime({ modelSeconds: j.expected_seconds, wallSeconds: j.expected_wall_seconds, calibration: j.calibration });
    const estText = est.seconds === null ? '' : est.calibrated
      ? ` (expected ${fmtDuration(est.seconds)}, ${est.note})` : ` (cost model's estimate ${fmtDuration(est.seconds)})`;
    add(meta, 
      el('dt', 'Limit set'), el('dd', { 'data-testid': 'job-limit-set' }, el('a', { href: `#/limits/${encodeURIComponent(j.limit_set)}` }, j.limit_set),
        j.limit_set_version !== undefined && j.limit_set_version !== null ? ` version ${j.limit_set_version}` : ''),
      el('dt', 'Created'), el('dd', fmtTime(j.created_at)),
      el('dt', 'Started / finished'), el('dd', `${fmtTime(j.started_at)} / ${fmtTime(j.finished_at)}`),
      el('dt', 'Run time'), el('dd', { 'data-testid': 'job-duration' }, `${fmtDuration(jobDuration(j))}${estText}`),
      j.attempts ? el('dt', 'Attempts') : null, j.attempts ? el('dd', String(j.attempts)) : null,
    );
  }
  function drawActions(j) {
    clear(actions);
    const active = isActive(j);
    add(actions, 
      el('a.btn', { href: `#/new?from=${j.id}`, 'data-testid': 'rerun' }, 'Re-run / edit scenario'),
      j.scenario ? el('button', { type: 'button', 'data-testid': 'download-scenario', onclick: () => downloadJson({ label: j.label, limit_set: j.limit_set, scenario: j.scenario }, `job-${j.id}-scenario.json`) }, 'Scenario JSON') : null,
      j.status === 'succeeded' ? el('a.btn', { href: api.exportUrl(j.id), download: `job-${j.id}.csv`, id: 'export-csv', 'data-testid': 'export-csv', title: 'Time histories of every channel', onclick: (e) => { e.preventDefault(); exportHistories(j.id); } }, 'Histories CSV') : null,
      j.status === 'succeeded' ? el('button', { type: 'button', 'data-testid': 'export-envelopes-csv', title: 'Extremes at every sleeper', onclick: () => exportCsv('envelopes') }, 'Envelopes CSV') : null,
      j.status === 'succeeded' ? el('button', { type: 'button', 'data-testid': 'export-checks-csv', title: 'Threshold checks per section', onclick: () => exportCsv('checks') }, 'Checks CSV') : null,
      active && can('cancel') ? el('button.danger', { type: 'button', 'data-testid': 'cancel-job', onclick: async () => { try { await api.cancel(j.id); toast(`Cancel requested for job ${j.id}`); } catch (err) { toast(err.message, true); } } }, 'Cancel job') : null,
    );
  }
  // the export needs the Bearer header, which a plain link cannot send: fetch it, save the blob
  async function exportHistories(jobId) {
    try { downloadBlob(await api.exportCsv(jobId), `job-${jobId}.csv`); } catch (err) { toast(`Could not export the histories: ${err.message}`, true); }
  }
  async function exportCsv(what) {
    try {
      if (what === 'envelopes') downloadText(envelopesCsv(await api.envelopes(id)), `job-${id}-envelopes.csv`);
      else downloadText(checksCsv((await api.result(id)).checks), `job-${id}-checks.csv`);
    } catch (err) { toast(`Could not export the ${what}: ${err.message}`, true); }
  }
  function drawStatus(j) {
    clear(statusPanel);
    if (j.status === 'queued') statusPanel.appendChild(el('div.panel', el('div.loading', 'Waiting for a free worker…')));
    else if (j.status === 'running') {
      statusPanel.appendChild(el('div.panel', el('div.loading', j.progress > 0
        ? `Simulating… ${Math.round(j.progress * 100)} % of the time steps`
        : 'Setting up the model (assembly, initial state)…')));
    }
    else if (j.status === 'failed') statusPanel.appendChild(el('div.error-box', { role: 'alert', 'data-testid': 'job-error' }, el('strong', 'The simulation failed'), el('pre', j.error || 'no message recorded')));
    else if (j.status === 'cancelled') statusPanel.appendChild(el('div.warn-box', 'This job was cancelled before it finished.'));
  }

  drawMeta(job); drawActions(job); drawStatus(job);

  async function poll() {
    if (stopped) return;
    try {
      const j = await api.job(id);
      if (stopped) return;
      updateProgressBar(prog, j.progress, j.status);
      if (j.status !== job.status) { clear(headStatus).appendChild(statusBadge(j.status)); drawActions(j); }
      drawMeta(j);
      drawStatus(j);
      job = j;
      if (j.status === 'succeeded') { await showResult(); return; }
      if (isActive(j)) { jobsActive(); timer = setTimeout(poll, 300); }
    } catch (err) {
      if (!stopped) timer = setTimeout(poll, 2000);
    }
  }

  async function showResult() {
    clear(body);
    body.appendChild(loading('Loading the result…'));
    let result;
    try {
      result = await api.result(id);
    } catch (err) {
      clear(body);
      body.appendChild(errorBox(err, 'Could not load the result'));
      return;
    }
    if (stopped) return;
    clear(body);
    renderResult(result);
  }

  function renderResult(result) {
    const checks = result.checks || [];
    const summary = result.summary || {};
    const inputs = result.inputs || null;
    const secList = (result.sections || []).map((s) => ({ ...s, start_m: Number(s.start_m), end_m: Number(s.end_m) }));
    const secLevels = worstBySection(checks);
    const unassessed = result.not_assessed || [];

    body.appendChild(summaryCards({ summary, checks, secList, secLevels, unassessed, quantities }));
    body.appendChild(sectionsPanel({ secList, secLevels, unassessed, quantities }));
    const alertsBox = el('div', { id: 'job-alerts', 'data-testid': 'job-alerts' }, loading('Loading alerts…'));
    body.appendChild(el('div.panel', el('div.panel-head', el('h2', 'Alerts raised by this job'),
      el('div.tools', el('a', { href: '#/alerts' }, 'Review all alerts ›'))), alertsBox));
    api.alerts({ job_id: id, limit: 500 }).then((data) => {
      const list = items(data);
      clear(alertsBox);
      if (unassessed.length) alertsBox.appendChild(notAssessedNote(unassessed));
      if (!list.length) { alertsBox.appendChild(el('div.empty', unassessed.length ? 'No alert raised, but not every section was assessed.' : 'No alert: every section stayed below its alert limits.')); return; }
      alertsBox.appendChild(jobAlertList(list, quantities));
    }).catch((err) => { clear(alertsBox).appendChild(errorBox(err, 'Could not load the alerts')); });

    // ---- force history
    const forcePanel = el('div.panel', { id: 'force-panel' });
    const xSel = el('select', { id: 'force-x', 'aria-label': 'Horizontal axis of the force plot', 'data-testid': 'force-x' },
      el('option', { value: 'time' }, 'time [s]'), el('option', { value: 'position' }, 'position along the track [m]'));
    const fullRange = el('input', { type: 'checkbox', id: 'force-full-range', 'data-testid': 'force-full-range' });
    add(forcePanel, el('div.panel-head', el('h2', 'Wheel-rail contact force per wheel'),
      el('div.tools', el('label.check', { for: 'force-full-range' }, fullRange, 'Scale to show every limit'), el('label', { for: 'force-x' }, 'Horizontal axis'), xSel)));
    forcePanel._fullRange = fullRange;
    const forceDiv = el('div.plot.tall', { id: 'force-plot', 'data-testid': 'force-plot' }, loading('Loading histories…'));
    forcePanel.appendChild(forceDiv);
    body.appendChild(forcePanel);

    // ---- channels
    const chanPanel = el('div.panel', { id: 'channels-panel' });
    const picker = el('div.channel-picker', { id: 'channel-picker', 'data-testid': 'channel-picker', role: 'group', 'aria-label': 'Channels to plot' });
    const chanDiv = el('div.plot', { id: 'channel-plot', 'data-testid': 'channel-plot' });
    add(chanPanel, el('div.panel-head', el('h2', 'Vehicle and monitored-point histories'), el('div.tools', el('span.hint', 'Pick channels; one panel per quantity, shared time axis. Drag to zoom, double-click to reset.'))), picker, chanDiv);
    body.appendChild(chanPanel);

    // ---- envelopes
    const envPanel = el('div.panel', { id: 'envelope-panel' });
    const envSel = el('select', { id: 'envelope-quantity', 'aria-label': 'Envelope quantity', 'data-testid': 'envelope-quantity' });
    const envDiv = el('div.plot.tall', { id: 'envelope-plot', 'data-testid': 'envelope-plot' }, loading('Loading envelopes…'));
    add(envPanel, el('div.panel-head', el('h2', 'Envelopes along the track'), el('div.tools', el('label', { for: 'envelope-quantity' }, 'Quantity'), envSel)),
      el('div.hint', 'Extreme value over the run at every sleeper. Bands: track sections, coloured and labelled by the level reached for this quantity; lines: the limits of each section.'), envDiv);
    body.appendChild(envPanel);

    // ---- track inputs
    const trackPanel = el('div.panel', { id: 'track-panel' });
    const trackDiv = el('div.plot.short', { id: 'track-plot', 'data-testid': 'track-plot' });
    const defectList = el('ul.small', { id: 'defect-list', 'data-testid': 'defect-list' });
    add(trackPanel, el('h2', 'Irregularity and defects on the track'), trackDiv, defectList);
    body.appendChild(trackPanel);

    // ---- checks table (with the re-check control for engineers and admins)
    let checksBox = checksPanel(checks, secList, quantities, { tools: can('recheck') ? recheckControl() : null });
    body.appendChild(checksBox);
    function showRecheck(answer) {
      const next = checksPanel(checks, secList, quantities, { recheck: answer, tools: recheckControl(answer) });
      checksBox.replaceWith(next);
      checksBox = next;
    }
    /** Limit set + optional version -> POST /jobs/{id}/recheck; the answer is shown beside the
     * stored levels, never stored. */
    function recheckControl(last) {
      const setSel = el('select', { 'aria-label': 'Limit set to re-check against', 'data-testid': 'recheck-set' }, el('option', { value: job.limit_set }, job.limit_set));
      const verIn = el('input', { type: 'text', inputmode: 'numeric', placeholder: 'latest', 'aria-label': 'Version (empty: the latest)', 'data-testid': 'recheck-version', style: { width: '70px' } });
      const out = el('span.small', { 'data-testid': 'recheck-msg', role: 'status' });
      api.limitSets().then((d) => {
        const names = items(d).map((x) => x.name);
        clear(setSel);
        for (const n of names) setSel.appendChild(el('option', { value: n }, n));
        setSel.value = last ? last.limit_set : job.limit_set;
      }).catch(() => { /* keep the job's own set */ });
      if (last) { verIn.value = last.requested_version ?? ''; }
      const go = el('button.small', { type: 'button', 'data-testid': 'recheck-run' }, 'Re-check');
      go.addEventListener('click', async () => {
        const v = verIn.value.trim();
        if (v && !/^\d+$/.test(v)) { out.textContent = 'The version is a whole number (empty: the latest).'; return; }
        go.disabled = true;
        out.textContent = 'Re-checking…';
        try {
          const answer = await api.recheck(id, setSel.value, v || undefined);
          showRecheck({ ...answer, requested_version: v });
        } catch (err) {
          out.textContent = `Not re-checked: ${err.message}`;
          go.disabled = false;
        }
      });
      return el('div.row.recheck-control', { style: { gap: '6px' } }, el('span.hint', 'Re-check against'), setSel, el('span.hint', 'version'), verIn, go,
        last ? el('button.small', { type: 'button', 'data-testid': 'recheck-clear', onclick: () => { const next = checksPanel(checks, secList, quantities, { tools: recheckControl() }); checksBox.replaceWith(next); checksBox = next; } }, 'Hide re-check') : null,
        last ? el('span.small', { 'data-testid': 'recheck-summary' }, 'worst ', levelBadge(last.worst_level), ' (not stored, no alert raised)') : null, out);
    }

    const runBox = runPanel(result.run);
    if (runBox) body.appendChild(runBox);

    plots.push(forceDiv, chanDiv, envDiv, trackDiv);
    const isStopped = () => stopped;
    loadHistories({ id, forceDiv, xSel, picker, chanDiv, checks, fullRange: forcePanel._fullRange, inputs, quantities, outputs, stopped: isStopped });
    loadEnvelopes({ id, envDiv, envSel, checks, secList, quantities, outputs, stopped: isStopped });
    drawTrack({ div: trackDiv, list: defectList, inputs, secList, secLevels, scenario: job.scenario });
  }

  if (job.status === 'succeeded') await showResult();
  else if (job.status === 'queued' || job.status === 'running') timer = setTimeout(poll, 300);

  return () => { stopped = true; clearTimeout(timer); plots.forEach(purge); };
}
