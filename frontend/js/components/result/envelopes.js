// Envelopes along the track: the extreme at every sleeper, with section bands coloured by the
// level reached and each section's limit lines.
import { api } from '../../api.js';
import { el, clear, errorBox, prettyQuantity, levels, LEVEL_COLOR } from '../../ui.js';
import { newPlot, plotMessage, baseLayout, axis, sectionBands, PALETTE, LIMIT_SHORT, LIMIT_DASH } from '../plots.js';
import { limitsOf, bandLabel } from '../../state/checks.js';
import { quantityByEnvelope } from '../../state/quantities.js';

/** Name and unit of an envelope: the checked quantity's (GET /quantities, read from that
 * envelope) when there is one, else the name's own words. */
function envelopeName(quantities, q) {
  const reg = quantityByEnvelope(quantities, q);
  if (reg) return { name: reg.label.charAt(0).toUpperCase() + reg.label.slice(1), unit: reg.unit };
  return prettyQuantity(q);
}

export async function loadEnvelopes({ id, envDiv, envSel, checks, secList, quantities = new Map(), stopped }) {
  let env;
  try {
    env = await api.envelopes(id);
  } catch (err) {
    plotMessage(envDiv, errorBox(err, 'Could not load the envelopes'));
    return;
  }
  if (stopped()) return;
  if (env && env.envelopes && !env.x_m) env = env.envelopes;
  const x = env.x_m || [];
  const qs = Object.keys(env).filter((k) => k !== 'x_m' && k !== 'section_id' && !/_min_/.test(k) && Array.isArray(env[k]) && typeof env[k][0] === 'number');
  clear(envSel);
  for (const q of qs) { const p = envelopeName(quantities, q); envSel.appendChild(el('option', { value: q }, `${p.name} [${p.unit}]`)); }
  if (qs.includes('rail_deflection_mm')) envSel.value = 'rail_deflection_mm';
  function draw() {
    const q = envSel.value;
    if (!q || !x.length) { plotMessage(envDiv, el('div.empty', 'No envelope data in this result.')); return; }
    const p = envelopeName(quantities, q);
    // the quantity checked on this envelope (GET /quantities "envelope"); none: "not checked"
    const reg = quantityByEnvelope(quantities, q);
    const qChecks = reg ? checks.filter((c) => c.quantity === reg.name) : [];
    const levelOf = (s) => bandLabel(checks, s, reg && reg.name);
    const traces = [{ type: 'scatter', mode: 'lines+markers', name: `${p.name} (max over run)`, x, y: env[q], line: { color: PALETTE[0], width: 1.6 }, marker: { size: 3 } }];
    const minKey = q.replace(/_(mm|kN|kPa)$/, '_min_$1');
    if (env[minKey]) traces.push({ type: 'scatter', mode: 'lines', name: `${p.name} (min over run)`, x, y: env[minKey], line: { color: '#7b8fa1', width: 1, dash: 'dot' } });
    // limit lines per section (segments), one trace per level so the legend names it
    for (const lvl of levels()) {
      const xs = []; const ys = [];
      for (const c of qChecks) {
        const lim = limitsOf(c)[lvl];
        const s = secList.find((t) => t.id === c.section_id);
        if (typeof lim !== 'number' || !s) continue;
        xs.push(s.start_m, s.end_m, null); ys.push(lim, lim, null);
      }
      if (xs.length) traces.push({ type: 'scatter', mode: 'lines', name: `${LIMIT_SHORT[lvl]} limit`, x: xs, y: ys, line: { color: LEVEL_COLOR[lvl], dash: LIMIT_DASH[lvl], width: 1.6 }, connectgaps: false, hoverinfo: 'y+name' });
    }
    const bands = sectionBands(secList, levelOf);
    const layout = baseLayout({
      xaxis: axis('position along the track [m]'),
      yaxis: axis(`${p.name.toLowerCase()} [${p.unit}]`, { rangemode: 'tozero' }),
      shapes: bands.shapes, annotations: bands.annotations,
      margin: { l: 70, r: 20, t: 60, b: 50 },
      legend: { orientation: 'h', x: 0, y: -0.2, yanchor: 'top', font: { size: 11 } },
      hovermode: 'closest',
    });
    newPlot(envDiv, traces, layout);
  }
  envSel.addEventListener('change', draw);
  draw();
}

