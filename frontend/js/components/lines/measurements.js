// A line's measurements for calibration (issue 22): the list, and the upload of a CSV of one
// (multipart POST /lines/{id}/measurements). The kinds, their columns and their fields are the
// service's (GET /measurement-kinds): the form builds its fields from them.
import { api } from '../../api.js';
import { el, field, fmtTime, toast } from '../../ui.js';
import { formatRange } from '../../state/chainage.js';
import { errorKey } from '../../state/lines.js';
import { can } from '../../auth.js';

const fieldsText = (f) =>
  Object.entries(f || {})
    .filter(([, v]) => v !== null && v !== undefined)
    .map(([k, v]) => `${k} ${typeof v === 'object' ? JSON.stringify(v) : v}`)
    .join(', ');

/** The row's delete button (for a role that may delete: GET /auth/roles), or null. */
function deleteButton(m, onDelete) {
  if (!onDelete || !can('submit')) return null;
  return el(
    'button.small.danger',
    { type: 'button', 'data-testid': `measurement-delete-${m.id}`, onclick: () => onDelete(m) },
    'Delete',
  );
}

/** The table of a line's measurements (newest first); onDelete(m) behind each row's Delete. */
export function measurementsTable(list, { onDelete } = {}) {
  if (!list.length) return el('div.empty', { 'data-testid': 'measurements-empty' }, 'No measurement on this line yet.');
  const head = ['Id', 'Name', 'Kind', 'Measured on', 'Stretch', 'Samples', 'Fields', 'Line version', 'Uploaded', ''];
  return el(
    'div.table-wrap',
    el(
      'table.data',
      { 'data-testid': 'measurements-table' },
      el(
        'thead',
        el(
          'tr',
          head.map((h) => el(h === 'Id' || h === 'Samples' ? 'th.num' : 'th', h)),
        ),
      ),
      el(
        'tbody',
        list.map((m) =>
          el(
            'tr',
            { 'data-testid': `measurement-row-${m.id}` },
            el('td.num', String(m.id)),
            el('td', m.name),
            el('td', m.kind),
            el('td', m.measured_on || '—'),
            el('td.mono', formatRange(m.from_m, m.to_m)),
            el('td.num', String(m.samples)),
            el('td.small', fieldsText(m.fields) || '—'),
            el('td', `v${m.line_version}`),
            el('td.small', `${fmtTime(m.created_at)}${m.created_by ? ` by ${m.created_by}` : ''}`),
            el('td', deleteButton(m, onDelete)),
          ),
        ),
      ),
    ),
  );
}

/** The inputs of a kind's fields ({name, type, required, description}), keyed by name. */
function kindFields(kind) {
  const out = new Map();
  for (const f of kind.fields) {
    const box = field({
      type: f.type === 'text' ? 'text' : 'number',
      label: `${f.name}${f.required ? '' : ' (optional)'}`,
      testid: `meas-field-${f.name}`,
      hint: f.description || null,
    });
    out.set(f.name, box);
  }
  return out;
}

/** The fields to send: each typed value (text as typed: the service reads numbers in form
 * fields), the kind, the name and the date. */
function formFields(kind, nameF, dateF, inputs) {
  const out = { kind: kind.kind, name: nameF.input.value.trim(), measured_on: dateF.input.value };
  for (const [k, box] of inputs) out[k] = box.input.value.trim().replace(',', '.');
  return out;
}

/** The upload form; kinds: GET /measurement-kinds' items; onUploaded(MeasurementOut). */
export function measurementUpload(lineId, kinds, onUploaded) {
  if (!can('submit')) return el('p.hint', 'Uploading a measurement needs the engineer role.');
  const kindF = field({
    type: 'select',
    label: 'Kind',
    testid: 'meas-kind',
    options: kinds.map((k) => [k.kind, k.kind]),
    onInput: () => showKind(),
  });
  const nameF = field({ label: 'Name', testid: 'meas-name', placeholder: 'RSMV run, km 12-14' });
  const dateF = field({ label: 'Measured on', type: 'date', testid: 'meas-date' });
  const fileIn = el('input', {
    type: 'file',
    accept: '.csv,.gz,text/csv',
    'data-testid': 'meas-file',
    id: 'meas-file',
  });
  const columns = el('label', { for: 'meas-file' });
  const extra = el('div.fields');
  const msg = el('div.field-error.hidden', { 'data-testid': 'meas-error' });
  const submit = el('button.primary', { type: 'submit', 'data-testid': 'meas-upload' }, 'Upload measurement');
  let inputs = new Map();
  const kindOf = () => kinds.find((k) => k.kind === kindF.input.value) || kinds[0];
  function showKind() {
    const kind = kindOf();
    columns.textContent = `CSV file with a header line: ${kind.columns.join(', ')}`;
    inputs = kindFields(kind);
    extra.replaceChildren(...inputs.values());
  }
  const show = (text) => {
    msg.textContent = text;
    msg.classList.toggle('hidden', !text);
  };
  const form = el(
    'form.upload-form',
    { 'data-testid': 'measurement-upload', novalidate: true },
    el('div.fields', kindF, nameF, dateF, el('div.field', columns, fileIn)),
    extra,
    el('div.row', { style: { marginTop: '8px' } }, submit),
    msg,
  );
  form.addEventListener('submit', async (e) => {
    e.preventDefault();
    show('');
    const file = fileIn.files && fileIn.files[0];
    if (!file) return show('choose the CSV file of the measurement');
    submit.disabled = true;
    try {
      const m = await api.uploadMeasurement(lineId, file, formFields(kindOf(), nameF, dateF, inputs));
      toast(`Measurement ${m.id} uploaded: ${m.samples} samples`);
      form.reset();
      showKind();
      onUploaded(m);
    } catch (err) {
      const fe = err.fieldErrors || [];
      show(fe.length ? fe.map((x) => `${errorKey(x.loc) || 'file'}: ${x.msg}`).join('; ') : err.message);
    } finally {
      submit.disabled = false;
    }
  });
  if (kinds.length) showKind();
  return form;
}

/** Asks, then deletes measurement m (DELETE /measurements/{id}); the service's refusal (409:
 * a calibration uses it) is shown in msg. -> whether it was deleted. */
async function deleteMeasurement(m, msg) {
  const text = `Delete measurement ${m.id} (${m.name}, ${m.kind}) and its data?`;
  if (!window.confirm(text)) return false;
  msg.textContent = '';
  msg.classList.add('hidden');
  try {
    await api.deleteMeasurement(m.id);
  } catch (err) {
    msg.textContent = `Measurement ${m.id} was not deleted: ${err.message}`;
    msg.classList.remove('hidden');
    return false;
  }
  toast(`Measurement ${m.id} deleted`);
  return true;
}

/** The measurements panel: list (each with its Delete) and upload. panel.setList(list) redraws
 * the list in place; onUploaded(MeasurementOut) after an upload, onDeleted(m) after a delete. */
export function measurementsPanel({ lineId, kinds, onUploaded, onDeleted }) {
  const box = el('div');
  const msg = el('div.field-error.hidden', { role: 'alert', 'data-testid': 'meas-delete-error' });
  const onDelete = async (m) => {
    if (await deleteMeasurement(m, msg)) onDeleted(m);
  };
  const panel = el(
    'div.panel',
    { 'data-testid': 'measurements-panel' },
    el('h2', 'Measurements'),
    el(
      'p.hint',
      'Measured on the track (a loaded deflection under a known axle load, axle-box accelerations): what a calibration fits the support stiffness to.',
    ),
    msg,
    box,
    el('h3', 'Upload a measurement'),
    measurementUpload(lineId, kinds, onUploaded),
  );
  panel.setList = (items) => box.replaceChildren(measurementsTable(items, { onDelete }));
  panel.setList([]);
  return panel;
}
