// node --test frontend/tests/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { formatWithSourceUnit, inSourceUnit } from '../js/state/units.js';

test('a level stored in mm shows its inches when the rule is defined in inches', () => {
  // 49 CFR 213.63 class 4: 2 in, stored as 2 x 25.4 mm
  assert.equal(formatWithSourceUnit(2 * 25.4, 'mm', 'in'), '50.8 mm (2 in)');
  assert.equal(formatWithSourceUnit(2.75 * 25.4, 'mm', 'in'), '69.85 mm (2.75 in)');
  assert.equal(inSourceUnit(1.25 * 25.4, 'mm', 'in'), '1.25 in');
});

test('no source unit, another quantity unit or no value: no inches', () => {
  assert.equal(formatWithSourceUnit(50.8, 'mm', undefined), '50.8 mm');
  assert.equal(inSourceUnit(50.8, 'kN', 'in'), '');
  assert.equal(inSourceUnit(null, 'mm', 'in'), '');
  assert.equal(inSourceUnit('abc', 'mm', 'in'), '');
});
