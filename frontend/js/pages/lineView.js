// Line view (#/lines/{id}?recording=RID&study=SID&version=N): the strip chart along the chainage
// (section bands, D1 level with limits, SD per window, a study's envelopes per run) with linked
// zoom; a click on a band opens that section below. The bands come from the study's sections
// when a study is chosen, else from the recording's quality. render() assembles the parts.
import { api, items } from '../api.js';
import { el, clear, errorBox, loading, reloadRoute } from '../ui.js';
import { can } from '../auth.js';
import { quantitiesOrEmpty } from '../catalog.js';
import { lineViewQuantities } from '../state/quantities.js';
import { formatRange } from '../state/chainage.js';
import { bandsFromQuality, bandsFromStudy, qualityRule } from '../state/strips.js';
import { stripChart } from '../components/lines/stripChart.js';
import { sectionPanel } from '../components/lines/sectionPanel.js';
import { comparePanel } from '../components/lines/compareRecordings.js';
import { calibrationPanels } from '../components/lines/calibration.js';
import { onRecordingsChanged } from '../components/lines/recordings.js';
import { lineMap } from '../components/lines/lineMap.js';
import { viewChoices } from '../components/lines/viewChoices.js';
import { bandList } from '../components/lines/bandList.js';
import { probabilisticOverlay, bandNote } from '../components/study/percentileBand.js';

async function limitsFor(name, version) {
  if (!name) return {};
  try {
    const set = version ? await api.limitSetVersion(name, version) : await api.limitSet(name);
    return (set && set.quantities) || {};
  } catch {
    return {};
  }
}

/** The line, its recordings and the service's quantities and outputs; null (an error box
 * shown) when they cannot be read. */
async function loadLine(main, id, version) {
  clear(main).appendChild(loading(`Loading line ${id}…`));
  try {
    const { outputs, quantities } = await quantitiesOrEmpty(); // the service's levels (limit lines), the outputs
    const [line, recs] = await Promise.all([api.line(id, version), api.recordings(id).then(items)]);
    return { line, recs, outputs, quantities };
  } catch (err) {
    clear(main).appendChild(errorBox(err, `Could not load line ${id}`, reloadRoute));
    return null;
  }
}

/** The view's choices from the address: the recording (the newest by default), study, compare, version. */
function viewQuery(params, recs) {
  return {
    recording: params.recording || (recs[0] ? String(recs[0].id) : ''),
    study: params.study || '',
    compare: params.compare || '',
    version: params.version || '',
  };
}

function pageHead(line) {
  return el(
    'div.page-head',
    el(
      'div',
      el('h1', { 'data-testid': 'line-view-title' }, `Line ${line.id} — ${line.name}`),
      el(
        'div.sub',
        { 'data-testid': 'line-view-sub' },
        `version ${line.version} · ${formatRange(line.start_m, line.end_m)} · ${(line.sections || []).length} sections`,
      ),
    ),
    el(
      'div.actions',
      el(
        'a.btn',
        { href: `#/lines?line=${encodeURIComponent(line.id)}`, 'data-testid': 'line-edit' },
        'Edit & recordings',
      ),
      el(
        'a.btn',
        { href: `#/lines/${encodeURIComponent(line.id)}/plan`, 'data-testid': 'line-plan' },
        'Maintenance plan',
      ),
      can('submit')
        ? el(
            'a.btn.primary',
            { href: `#/studies/new?line=${encodeURIComponent(line.id)}`, 'data-testid': 'line-new-study' },
            'New study…',
          )
        : null,
    ),
  );
}

function stripPanel(chartDiv) {
  return el(
    'div.panel',
    el(
      'div.panel-head',
      el('h2', 'Strip chart'),
      el(
        'div.tools',
        el(
          'span.hint',
          'Drag on any strip to zoom: every strip follows. Double-click to zoom out. Click a section band to open it.',
        ),
      ),
    ),
    chartDiv,
  );
}

const envelope = (sid, name) => (sid && name ? api.studyEnvelope(sid, name).catch(() => null) : null);
const sectionsOf = (sid) =>
  sid
    ? api
        .studySections(sid)
        .then(items)
        .catch(() => null)
    : null;

/** What the strips draw: the chosen recording (its quality and profile, the geometry limits),
 * the study (its sections, envelopes and limits) and the study compared with (cmpId). */
async function loadStrips(q, recs, quantities) {
  const rec = q.recording ? recs.find((r) => String(r.id) === q.recording) || null : null;
  const cmpId = q.study && q.compare && q.compare !== q.study ? q.compare : '';
  // what the strips draw, read from GET /quantities; an envelope only of a quantity it lists
  const drawn = lineViewQuantities(quantities);
  const [cmpSections, cmpForce, cmpDeflection] = await Promise.all([
    sectionsOf(cmpId),
    envelope(cmpId, drawn.force),
    envelope(cmpId, drawn.deflection),
  ]);
  const [recording, profile, study, studySections, force, deflection] = await Promise.all([
    rec && rec.quality ? rec : q.recording ? api.recording(q.recording).catch(() => null) : null,
    q.recording ? api.profile(q.recording).catch(() => null) : null,
    q.study ? api.study(q.study).catch((e) => ({ error: e })) : null,
    sectionsOf(q.study),
    envelope(q.study, drawn.force),
    envelope(q.study, drawn.deflection),
  ]);
  const quality = recording && recording.quality;
  // the geometry rules the quality was computed with (quality.rules), else the set's own
  const set =
    quality && quality.rules ? {} : await limitsFor(quality && quality.limit_set, quality && quality.limit_set_version);
  const geo = {
    d1: drawn.d1 && (qualityRule(quality, drawn.d1) || set[drawn.d1]),
    sd: drawn.sd && (qualityRule(quality, drawn.sd) || set[drawn.sd]),
  };
  const resp = study && !study.error ? await limitsFor(study.limit_set, study.limit_set_version) : {};
  const cmp = { cmpId, cmpSections, cmpForce, cmpDeflection };
  return { ...cmp, drawn, recording, profile, study, studySections, force, deflection, quality, geo, resp };
}

/** The note under the choices: where the bands come from, and a study that could not be loaded. */
function bandNotes(q, d) {
  const notes = [];
  if (d.studySections)
    notes.push(
      `Section bands: worst level of study ${q.study}.${d.cmpId ? ` Envelopes: study ${q.study} solid, study ${d.cmpId} dashed.` : ''}`,
    );
  else if (d.quality)
    notes.push(`Section bands: geometry level of recording ${d.recording.id} (${d.recording.recorded_on}).`);
  else notes.push('Section bands: no recording or study chosen, every section is not assessed.');
  if (d.studySections && bandNote(d.study)) notes.push(bandNote(d.study));
  if (d.study && d.study.error) notes.push(`Study ${q.study} could not be loaded: ${d.study.error.message}`);
  return notes.join(' ');
}

/** The line on the map (GET /lines/{id}/sections.geojson: cut by the service) before `before`,
 * when it has one; view.map is set once it is drawn. */
async function mapPanel(main, view, bands, before) {
  const { line, q } = view;
  if (!line.geometry) return;
  const mapDiv = el('div.plot.line-map', { id: 'line-map', 'data-testid': 'line-map' });
  const mapNote = el('div.hint', { 'data-testid': 'line-map-note' });
  main.insertBefore(
    el(
      'div.panel',
      { 'data-testid': 'line-map-panel' },
      el(
        'div.panel-head',
        el('h2', 'On the map'),
        el(
          'div.tools',
          el(
            'span.hint',
            "The line's outline from its coordinates (WGS84, drawn in a local plane); sections coloured as their bands. Click a section to open it.",
          ),
        ),
      ),
      mapNote,
      mapDiv,
    ),
    before,
  );
  try {
    const fc = await api.lineSectionsGeoJson(line.id, { study_id: q.study || undefined });
    view.map = lineMap(mapDiv, {
      outline: line.geometry.coordinates,
      fc,
      bands,
      onSelect: (sid) => openSection(view, sid),
    });
    mapNote.textContent = `${fc.features.length} sections of version ${fc.line_version}${q.study ? `, levels of study ${q.study}` : ''}.`;
  } catch (err) {
    mapNote.textContent = `The sections could not be placed on the map: ${err.message}`;
  }
}

/** Section sid opened in the section box (and chosen on the map): its quality and study figures. */
function openSection(view, sid) {
  const { line, q, data: d, sectionBox } = view;
  const s = (line.sections || []).find((x) => x.id === sid);
  if (!s) return;
  if (view.map) view.map.select(sid);
  const qa = d.quality && (d.quality.sections || []).find((x) => x.section_id === sid);
  const si = d.studySections && d.studySections.find((x) => x.section_id === sid);
  const ci = d.cmpSections && d.cmpSections.find((x) => x.section_id === sid);
  const panel = sectionPanel({
    lineId: line.id,
    section: s,
    quality: qa || null,
    hasRecording: !!d.quality,
    studyItem: si || null,
    studyId: q.study,
    compareItem: ci || null,
    compareId: d.cmpId,
    outputs: view.outputs,
    onClose: () => clear(sectionBox),
  });
  clear(sectionBox).appendChild(panel);
  panel.focus();
  panel.scrollIntoView({ block: 'nearest' });
}

/** The strip chart over the line's stretch; -> its stop(). */
function drawStrips(chartDiv, view, bands, onBandClick) {
  const { line, q, data: d } = view;
  const from = Number.isFinite(line.start_m) ? line.start_m : 0;
  const to = Number.isFinite(line.end_m) ? line.end_m : from + 1000;
  return stripChart(chartDiv, {
    from,
    to,
    bands,
    profile: d.profile,
    d1Limits: d.geo.d1,
    sd: d.quality && d.quality.sd,
    sdLimits: d.geo.sd,
    defects: d.quality && d.quality.isolated_defects,
    force: d.force,
    deflection: d.deflection,
    studyId: q.study,
    compare: d.cmpId ? { id: d.cmpId, force: d.cmpForce, deflection: d.cmpDeflection } : null,
    forceLimits: d.resp[d.drawn.force],
    deflectionLimits: d.resp[d.drawn.deflection],
    noStudyText: q.study
      ? `Study ${q.study} has no envelope (yet).`
      : "No study chosen: each run's envelope shows here.",
    overlay: probabilisticOverlay(d.study, d.studySections),
    onBandClick,
  });
}

/** The view of the line as the service holds it (its version from params, else the newest)
 * drawn into `top`: head, choices, strip chart, map, bands, section box and the comparison.
 * -> {line, stop}, or null (an error box shown) when the line cannot be read. */
async function drawView(top, params) {
  const loaded = await loadLine(top, params.id, params.version);
  if (!loaded) return null;
  const { line, recs, outputs, quantities } = loaded;
  const q = viewQuery(params, recs);
  const choices = await viewChoices({ lineId: line.id, q, recs });
  const chartDiv = el('div.plot.strip-chart', { id: 'strip-chart', 'data-testid': 'strip-chart' });
  const sectionBox = el('div', { id: 'section-box' });
  clear(top).append(pageHead(line), choices.panel, stripPanel(chartDiv), sectionBox);

  const data = await loadStrips(q, recs, quantities);
  const bands = data.studySections
    ? bandsFromStudy(line.sections, data.studySections)
    : bandsFromQuality(line.sections, data.quality);
  choices.note.textContent = bandNotes(q, data);
  const view = { line, q, outputs, sectionBox, data, map: null };
  await mapPanel(top, view, bands, chartDiv.parentNode);
  const open = (sid) => openSection(view, sid);
  const stopStrips = drawStrips(chartDiv, view, bands, open);
  // the band list as text too (not colour alone), each opening its section
  top.insertBefore(bandList(bands, open), sectionBox);
  // two recordings of the line compared: what changed
  const cmpPanel = comparePanel({ lineId: line.id, recs });
  top.append(cmpPanel);
  if (params.section) open(params.section);
  const stop = () => {
    stopStrips();
    cmpPanel.stop();
    if (view.map) view.map.stop();
  };
  return { line, stop };
}

/** The address `hash` without its ?version= (the view then shows the newest version). */
function withoutVersion(hash) {
  const [path, query = ''] = hash.split('?');
  const p = new URLSearchParams(query);
  p.delete('version');
  const s = p.toString();
  return s ? `${path}?${s}` : path;
}

export async function render(main, params) {
  const top = el('div', { 'data-testid': 'line-view-top' });
  clear(main).appendChild(top);
  let shown = await drawView(top, params);
  if (!shown) return null;
  let stopped = false;
  let seq = 0;
  let query = { ...params };
  /** The view drawn again from the service; the calibration panels below stay. */
  const redraw = async () => {
    const mine = ++seq;
    if (shown) shown.stop();
    shown = null;
    top.style.minHeight = `${top.offsetHeight}px`; // the panels below keep their place meanwhile
    const next = await drawView(top, query);
    if (stopped || mine !== seq) return next && next.stop();
    top.style.minHeight = '';
    shown = next;
  };
  // a calibration applied wrote a new version: the view shows the newest (GET /lines/{id}; the
  // address loses its ?version=)
  const onApplied = () => {
    query = { ...query, version: '' };
    history.replaceState(null, '', withoutVersion(location.hash));
    return redraw();
  };
  // a recording uploaded on the page (the calibration's chooser): the choices and strips know it
  const unlisten = onRecordingsChanged(shown.line.id, redraw);
  // the line's measurements and calibrations (issue 22)
  const calPanels = calibrationPanels(shown.line, { onApplied });
  main.append(calPanels);
  return () => {
    stopped = true;
    unlisten();
    if (shown) shown.stop();
    calPanels.stop();
  };
}
