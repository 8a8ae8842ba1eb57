// The threshold quantities as the service lists them (GET /api/v1/quantities: {items: [{name,
// label, unit, direction ("above"|"below"), source (the result's summary / section key, e.g.
// "max_rail_deflection_mm"), modes}], levels: [...]}) (pure: no DOM).

/** The answer's items, keyed by name (a Map, in the service's order). */
export function quantityMap(answer) {
  const m = new Map();
  for (const q of (answer && Array.isArray(answer.items) ? answer.items : [])) if (q && q.name) m.set(q.name, q);
  return m;
}

/** The quantity read from the result's per-sleeper envelope `key` (GET /quantities "envelope",
 * e.g. "wheel_rail_force_max_kN" -> wheel_rail_force_kN), or null (e.g. "pad_force_kN": no
 * quantity is checked on it). */
export function quantityByEnvelope(quantities, key) {
  for (const q of quantities.values()) if (q.envelope && q.envelope === key) return q;
  return null;
}

/** The quantity whose value is the result's `key` (summary or section field), or null. */
export function quantityBySource(quantities, key) {
  for (const q of quantities.values()) if (q.source === key) return q;
  return null;
}

/** The quantities checked on a time-history quantity (e.g. "wheel_rail_force_kN"): those whose
 * source is that quantity's maximum or minimum (max_wheel_rail_force_kN, min_wheel_rail_force_kN). */
export function quantitiesOnChannel(quantities, channelQuantity) {
  const want = new Set([`max_${channelQuantity}`, `min_${channelQuantity}`, channelQuantity]);
  return [...quantities.values()].filter((q) => want.has(q.source));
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
