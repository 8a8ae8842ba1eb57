// Track sections: id, label, extent and overrides of the track preset's parameters.
import { el, fmt, nextId } from '../../ui.js';
import { presetParams, getPath, labelFor, overrideChoices } from '../../state/params.js';

export function sectionsFieldset(ctx) {
  const { st, presets, renderForm, changed, formCol } = ctx;
  const fs = el('fieldset', { 'data-testid': 'sections-fieldset' }, el('legend', 'Track sections'));
  fs.appendChild(el('p.hint', 'Checks and alerts are made per section. Any track parameter may be overridden inside a section (e.g. a soft ballast).'));
  const choices = overrideChoices((presets.tracks || {})[st.track.preset], presets.choices || {});
  const base = presetParams((presets.tracks || {})[st.track.preset]);
  const table = el('table.rows-table', { id: 'sections-table', 'data-testid': 'sections-table' },
    el('thead', el('tr', el('th', { style: { width: '80px' } }, 'Id'), el('th', { style: { width: '150px' } }, 'Label'), el('th', { style: { width: '95px' } }, 'Start [m]'), el('th', { style: { width: '95px' } }, 'End [m]'), el('th', 'Overrides of the track preset'), el('th', { style: { width: '70px' } }, el('span.hidden', 'Remove')))));
  const tbody = el('tbody');
  table.appendChild(tbody);
  st.sections.forEach((sec, i) => {
    const cellInput = (key, type, aria) => {
      const id = nextId('sec');
      const input = el('input', {
        id, type: 'text', inputmode: type === 'number' ? 'decimal' : null, 'data-numeric': type === 'number' ? 'true' : null, 'aria-label': `Section ${i + 1} ${aria}`,
        'data-path': `sections.${i}.${key}`, 'data-testid': `section-${i}-${key}`,
      });
      input.value = sec[key];
      input.addEventListener('input', () => { sec[key] = input.value; changed(); });
      return el('td', el('div.field', input));
    };
    const ovCell = el('td', { 'data-path': `sections.${i}.track` });
    sec.overrides.forEach((o, j) => {
      const sel = el('select', { 'aria-label': `Section ${i + 1} override ${j + 1} parameter`, 'data-testid': `section-${i}-override-${j}-param` });
      const opts = choices.includes(o.path) || !o.path ? choices : [o.path, ...choices];
      for (const c of opts) { const lf = labelFor(c); sel.appendChild(el('option', { value: c }, `${c.split('.').slice(0, -1).join(' ')} ${lf.text}${lf.unit ? ` [${lf.unit}]` : ''}`.trim())); }
      sel.value = o.path;
      if (!o.path) o.path = sel.value;
      const input = el('input', {
        type: 'text', inputmode: 'decimal', 'data-numeric': 'true', 'aria-label': `Section ${i + 1} override ${j + 1} value`,
        'data-path': `sections.${i}.track.${o.path}`, 'data-testid': `section-${i}-override-${j}-value`,
        placeholder: (() => { const b = getPath(base, o.path); return b !== undefined ? `preset ${fmt(b)}` : ''; })(),
      });
      input.value = o.value;
      sel.addEventListener('change', () => { o.path = sel.value; renderForm(); });
      input.addEventListener('input', () => { o.value = input.value; changed(); });
      const rm = el('button.small', { type: 'button', 'aria-label': `Remove override ${j + 1} of section ${i + 1}`, onclick: () => { sec.overrides.splice(j, 1); renderForm(); } }, '×');
      ovCell.appendChild(el('div.field', el('div.row', { style: { gap: '4px', flexWrap: 'nowrap' } }, sel, input, rm)));
    });
    ovCell.appendChild(el('button.small', {
      type: 'button', 'data-testid': `section-${i}-add-override`,
      onclick: () => { sec.overrides.push({ path: choices.find((c) => !sec.overrides.some((o) => o.path === c)) || choices[0] || 'ballast.stiffness_N_per_m', value: '' }); renderForm(); },
    }, '+ override'));
    const rm = el('button.small.danger', { type: 'button', 'aria-label': `Remove section ${i + 1}`, 'data-testid': `section-${i}-remove`, onclick: () => { st.sections.splice(i, 1); renderForm(); } }, 'Remove');
    tbody.appendChild(el('tr', { 'data-testid': `section-row-${i}` },
      cellInput('id', 'text', 'id'), cellInput('label', 'text', 'label'), cellInput('start_m', 'number', 'start [m]'), cellInput('end_m', 'number', 'end [m]'), ovCell, el('td', rm)));
  });
  fs.appendChild(table);
  fs.appendChild(el('div.row', { style: { marginTop: '6px' } },
    el('button', {
      type: 'button', id: 'add-section', 'data-testid': 'add-section',
      onclick: () => {
        const last = st.sections[st.sections.length - 1];
        const start = last ? last.end_m : '0';
        st.sections.push({ id: `S${st.sections.length + 1}`, label: '', start_m: start, end_m: st.track_length_m || '', overrides: [{ path: 'ballast.stiffness_N_per_m', value: '' }] });
        renderForm();
        const inputs = formCol.querySelectorAll('[data-testid^="section-"][data-testid$="-id"]');
        if (inputs.length) inputs[inputs.length - 1].focus();
      },
    }, '+ Add section'),
    st.sections.length ? null : el('span.hint', 'No sections: the whole track is one section.')));
  return fs;
}
