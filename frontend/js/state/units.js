// A level stored in SI shown with the unit its source defines it in (pure: no DOM).

/** Millimetres per source unit a limit rule may name in `defined_in` (1 in = 25.4 mm exactly,
 * the international inch). */
export const MM_PER_UNIT = { in: 25.4 };

/** The value in the source unit, as text ("2", "2.75"), or '' when the rule is not defined in
 * another unit, the quantity is not in mm, or the value is not a number. */
export function inSourceUnit(value, unit, definedIn) {
  const f = MM_PER_UNIT[definedIn];
  if (!f || unit !== 'mm' || typeof value !== 'number' || !Number.isFinite(value)) return '';
  return `${Number((value / f).toFixed(4))} ${definedIn}`;
}

/** "50.8 mm (2 in)" for a rule defined in inches; "50.8 mm" otherwise. */
export function formatWithSourceUnit(value, unit, definedIn) {
  const src = inSourceUnit(value, unit, definedIn);
  const base = `${Number(Number(value).toFixed(4))} ${unit}`;
  return src ? `${base} (${src})` : base;
}
