// The threshold quantities as the service lists them (GET /api/v1/quantities: {items: [{name,
// label, unit, direction ("above"|"below"), source (the result's summary / section key, e.g.
// "max_rail_deflection_mm"), modes, envelope, channel}], levels: [...]}) (pure: no DOM). The
// envelope and history channel a quantity is drawn on come from its output (state/outputs.js).

/** The answer's items, keyed by name (a Map, in the service's order). */
export function quantityMap(answer) {
  const m = new Map();
  for (const q of (answer && Array.isArray(answer.items) ? answer.items : [])) if (q && q.name) m.set(q.name, q);
  return m;
}

/** The quantity whose value is the result's `key` (summary or section field), or null. */
export function quantityBySource(quantities, key) {
  for (const q of quantities.values()) if (q.source === key) return q;
  return null;
}

/** Display label of a quantity name, capitalised ("rail deflection" -> "Rail deflection"); the
 * name itself when the service does not list it. */
export function quantityLabel(quantities, name) {
  const q = quantities.get(name);
  const t = q && q.label ? q.label : String(name || '');
  return t.charAt(0).toUpperCase() + t.slice(1);
}

/** Unit of a quantity (from the registry, else the check row's). */
export function quantityUnit(quantities, name, fallback = '') {
  const q = quantities.get(name);
  return (q && q.unit) || fallback;
}
