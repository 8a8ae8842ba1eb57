// One section of a line, opened from its band on the strip chart: where it is (km+m), its track
// overrides, its geometry figures in the chosen recording, a study's results per run, and its
// history across studies (GET /lines/{id}/sections/{sid}/history).
import { api, items } from '../../api.js';
import { el, clear, fmt, levelBadge, loading } from '../../ui.js';
import { formatRange } from '../../state/chainage.js';
import { NOT_ASSESSED } from '../../state/checks.js';
import { notAssessedBadge } from '../badges.js';
import { outputColumns, worstOf } from '../../state/outputs.js';
import { sectionDistribution } from '../study/sectionDistribution.js';

/** One row per run, one column per solver output the runs carry (GET /outputs). */
function runsTable(runs, outputs) {
  const cols = outputColumns(outputs, runs);
  return el(
    'div.table-wrap',
    el(
      'table.data',
      { 'data-testid': 'section-runs' },
      el(
        'thead',
        el(
          'tr',
          el('th', 'Run'),
          ...cols.map((c) => el('th.num', { 'data-output': c.key }, c.title)),
          el('th', 'Level'),
        ),
      ),
      el(
        'tbody',
        runs.map((r, k) =>
          el(
            'tr',
            { 'data-level': r.assessed === false ? NOT_ASSESSED : r.level || 'ok' },
            el('td', `${Number.isInteger(r.run) ? r.run + 1 : k + 1}: ${r.vehicle} ${r.speed_kmh} km/h`),
            ...cols.map((c) => el('td.num', { 'data-output': c.key }, fmt(r[c.key], 4))),
            el('td', r.assessed === false ? notAssessedBadge() : levelBadge(r.level)),
          ),
        ),
      ),
    ),
  );
}

/** What the chosen recording says of the section: its level and figures, not assessed where the
 * recording does not cover it, or that no recording is chosen. */
function geometryFigures(quality, hasRecording) {
  if (quality)
    return [
      quality.assessed === false || quality.level === NOT_ASSESSED ? notAssessedBadge() : levelBadge(quality.level),
      ` max SD ${fmt(quality.max_sd_mm, 3)} mm, max isolated ${fmt(quality.max_isolated_mm, 3)} mm`,
    ];
  return hasRecording
    ? notAssessedBadge(null, { title: 'The recording does not cover this section' })
    : 'no recording chosen';
}

/** Where the section is, its length, its track overrides and its geometry figures. */
function sectionFacts(section, quality, hasRecording) {
  return el(
    'dl.kv',
    el('dt', 'Stretch'),
    el('dd.mono', { 'data-testid': 'section-panel-stretch' }, formatRange(section.start_m, section.end_m, 1)),
    el('dt', 'Length'),
    el('dd', `${fmt(section.end_m - section.start_m, 4)} m`),
    el('dt', 'Track overrides'),
    el(
      'dd',
      { 'data-testid': 'section-panel-track' },
      section.track && Object.keys(section.track).length
        ? el('code', JSON.stringify(section.track))
        : "none (the line's track)",
    ),
    el('dt', 'Geometry (recording)'),
    el('dd', geometryFigures(quality, hasRecording)),
  );
}

/** A study's results on the section: its runs table and its distribution (probabilistic). */
function studyResults(it, id, outputs) {
  return [
    el('h3', `Study ${id || ''} results per run`),
    it.runs && it.runs.length ? runsTable(it.runs, outputs) : el('div.empty', 'No run reached this section.'),
    sectionDistribution(it),
  ];
}

/** One study of the section's history (an entry of GET /lines/{id}/sections/{sid}/history), its
 * link opening the line view on that study, recording and section. */
function historyRow(x, cols, lineId, section) {
  return el(
    'tr',
    { 'data-testid': `history-${x.study_id}` },
    el(
      'td',
      el(
        'a',
        {
          href: `#/lines/${encodeURIComponent(lineId)}?study=${x.study_id}${x.recording_id ? `&recording=${x.recording_id}` : ''}&section=${encodeURIComponent(section.id)}`,
        },
        `study ${x.study_id}`,
      ),
      x.label ? el('div.hint', x.label) : null,
    ),
    el('td', x.recorded_on || '—'),
    el('td.num', String(x.line_version ?? '—')),
    ...cols.map((c) => el('td.num', { 'data-output': c.key }, fmt(worstOf(x.runs || [], c.key, c.extreme), 4))),
    el('td', x.assessed === false ? notAssessedBadge() : levelBadge(x.worst_level)),
  );
}

/** The section's history across studies, or a note that no study assessed it. */
function historyTable(list, outputs, lineId, section) {
  if (!list.length) return el('div.empty', 'No study has assessed this section yet.');
  // the worst of each output over a study's runs (largest maximum, smallest minimum)
  const cols = outputColumns(
    outputs,
    list.flatMap((x) => x.runs || []),
  );
  return el(
    'div.table-wrap',
    el(
      'table.data',
      { 'data-testid': 'section-history' },
      el(
        'thead',
        el(
          'tr',
          el('th', 'Study'),
          el('th', 'Recorded on'),
          el('th.num', 'Line version'),
          ...cols.map((c) => el('th.num', { 'data-output': c.key }, c.title)),
          el('th', 'Worst level'),
        ),
      ),
      el(
        'tbody',
        list.map((x) => historyRow(x, cols, lineId, section)),
      ),
    ),
  );
}

/** Load the section's history into `hist` (replacing what it shows). */
function loadHistory(hist, { lineId, section, outputs }) {
  clear(hist).appendChild(loading('Loading the history…'));
  api
    .sectionHistory(lineId, section.id)
    .then((h) => {
      clear(hist).appendChild(historyTable(items(h), outputs, lineId, section));
    })
    .catch((err) => {
      clear(hist).appendChild(
        el(
          'div.empty',
          { 'data-testid': 'section-history-unavailable' },
          `The history could not be loaded: ${err.message}`,
        ),
      );
    });
}

/** section: the line's section; quality: its entry in the recording's quality.sections (or null);
 * studyItem: its entry in GET /studies/{id}/sections (or null); outputs: GET /outputs
 * (state/outputs.js), the columns of the run and history tables. */
export function sectionPanel({
  lineId,
  section,
  quality,
  hasRecording = true,
  studyItem,
  studyId,
  compareItem,
  compareId,
  outputs = [],
  onClose,
}) {
  const hist = el('div');
  const box = el(
    'div.panel.section-panel',
    { 'data-testid': `section-panel-${section.id}`, tabindex: '-1' },
    el(
      'div.panel-head',
      el('h2', `Section ${section.id}${section.label ? ` — ${section.label}` : ''}`),
      el(
        'div.tools',
        el('button.small', { type: 'button', onclick: onClose, 'data-testid': 'section-panel-close' }, 'Close'),
      ),
    ),
    sectionFacts(section, quality, hasRecording),
    ...[
      [studyItem, studyId],
      [compareItem, compareId],
    ]
      .filter(([it]) => it)
      .map(([it, id]) => studyResults(it, id, outputs)),
    el('h3', 'History across studies'),
    hist,
  );
  hist.appendChild(
    el(
      'button.small',
      {
        type: 'button',
        'data-testid': 'section-history-load',
        onclick: () => loadHistory(hist, { lineId, section, outputs }),
      },
      'Show every study of this section',
    ),
  );
  return box;
}
