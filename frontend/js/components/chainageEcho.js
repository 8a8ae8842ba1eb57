// The km+m a chainage input reads as, shown beside it and updated as the engineer types
// ("= 12+400"); the reading is state/chainage.js readChainageField, the one reader of every
// chainage field of the dashboard (the line editor's sections, the study form's From and To).
import { el } from '../ui.js';
import { readChainageField } from '../state/chainage.js';

/** opts: {testid, range: () => {from_m, to_m, name} | null, onRead(reading)}. Returns the echo
 * element (put it next to the input); onRead gets every reading ({value, shown} or
 * {error, shown}), at once and on each input. */
export function chainageEcho(input, { testid, range = () => null, onRead } = {}) {
  const echo = el('div.chainage-echo', { 'data-testid': testid, 'aria-live': 'polite' });
  const update = () => {
    const r = readChainageField(input.value, range());
    echo.textContent = r.shown ? `= ${r.shown}` : '';
    echo.title = r.shown ? `read as ${r.shown} (km+m)` : '';
    echo.classList.toggle('bad', !!r.error);
    if (onRead) onRead(r);
  };
  input.addEventListener('input', update);
  update();
  return echo;
}
