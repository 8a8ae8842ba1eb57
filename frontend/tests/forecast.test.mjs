// node --test frontend/tests/  (node's own test runner, no packages)
import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  defaultTraffic, trafficBody, trafficFigures, trafficErrors, levelAt, timelineSpans, valueAt, profileAt,
} from '../js/state/forecast.js';

const LEVELS = ['alert', 'intervention', 'immediate_action'];

test('the figures are read from the POST /forecasts/traffic answer, per run', () => {
  const answer = {
    study_id: 4,
    axle_load_kN: [122.5, null, 160],
    items: [{ run: 2, mgt_per_year: 7.5 }, { run: 0, mgt_per_year: 1.25 }],
    mgt_per_year: 8.75,
  };
  assert.deepEqual(trafficFigures(answer, 3), { axleLoad: [122.5, null, 160], mgt: [1.25, null, 7.5], total: 8.75 });
  assert.deepEqual(trafficFigures(null, 2), { axleLoad: [null, null], mgt: [null, null], total: null });
});

test('a 422 on the traffic lands on the run it names, the rest apart', () => {
  const sent = [{ run: 1, trains_per_day: 0, axles_per_train: 4 }, { run: 3, trains_per_day: 2, axles_per_train: null }];
  const { rows, rest } = trafficErrors([
    { loc: ['body', 'traffic', 0, 'trains_per_day'], msg: 'Input should be greater than 0' },
    { loc: ['body', 'traffic', 1, 'axles_per_train'], msg: 'Input should be a valid integer' },
    { loc: ['body', 'traffic', 1, 'run'], msg: 'Value error, run must be an index' },
    { loc: ['body', 'study_id'], msg: 'study 9 not found' },
  ], sent);
  assert.deepEqual([...rows.keys()], [1, 3]);
  assert.deepEqual(rows.get(1).get('trains_per_day'), ['Input should be greater than 0']);
  assert.deepEqual(rows.get(3).get('axles_per_train'), ['Input should be a valid integer']);
  assert.deepEqual(rows.get(3).get('run'), ['run must be an index']);
  assert.deepEqual(rest, ['study_id: study 9 not found']);
});

test('the traffic body: used rows, numbers read with a decimal comma, null where none', () => {
  const rows = [
    { run: 0, trains_per_day: '12,5', axles_per_train: '8', use: true },
    { run: 1, trains_per_day: '3', axles_per_train: '4', use: false },
    { run: 2, trains_per_day: 'many', axles_per_train: '', use: true },
  ];
  assert.deepEqual(trafficBody(rows), [
    { run: 0, trains_per_day: 12.5, axles_per_train: 8 },
    { run: 2, trains_per_day: null, axles_per_train: null },
  ]);
});

test('traffic rows start from the study traffic, else one per run', () => {
  const study = { runs: [{}, {}], traffic: [{ run: 1, trains_per_day: 5, axles_per_train: 8 }] };
  const rows = defaultTraffic(study);
  assert.deepEqual(rows.map((r) => r.use), [false, true]);
  assert.deepEqual(trafficBody(rows), [{ run: 1, trains_per_day: 5, axles_per_train: 8 }]);
  assert.deepEqual(defaultTraffic({ runs: [{}] }).map((r) => r.use), [true]);
});

test('level at a year and the time line spans follow years_to_<level>', () => {
  const item = { years_to_alert: 2, years_to_intervention: 5.5, years_to_immediate_action: null };
  assert.equal(levelAt(item, 1.9, LEVELS), null);
  assert.equal(levelAt(item, 2, LEVELS), 'alert');
  assert.equal(levelAt(item, 9, LEVELS), 'intervention');
  assert.deepEqual(timelineSpans(item, 10, LEVELS), [
    { level: null, from: 0, to: 2 }, { level: 'alert', from: 2, to: 5.5 }, { level: 'intervention', from: 5.5, to: 10 },
  ]);
  assert.deepEqual(timelineSpans({ years_to_alert: 0 }, 4, LEVELS), [{ level: 'alert', from: 0, to: 4 }]);
  assert.deepEqual(timelineSpans({}, 4, LEVELS), [{ level: null, from: 0, to: 4 }]);
});

test('interpolation and the profile of a slider position', () => {
  assert.equal(valueAt([0, 1, 2], [0, 10, 30], 1.5), 20);
  assert.equal(valueAt([0, 1], [0, 1], 3), null);
  const p = { years: [0, 1, 2], chainage_m: [0, 1], settlement_mm: [[0, 0], [1, 2], [2, 3]] };
  assert.deepEqual(profileAt(p, 1.2), { year: 1, chainage_m: [0, 1], settlement_mm: [1, 2] });
  assert.equal(profileAt(p, 9).year, 2);
  assert.equal(profileAt({}, 0).year, null);
});

test('the recording a forecast starts from: the newest by date then upload, said with the study\'s', async () => {
  const { newestRecording, startText } = await import('../js/state/forecast.js');
  const recs = [{ id: 3, recorded_on: '2025-03-01' }, { id: 5, recorded_on: '2026-03-01' }, { id: 4, recorded_on: '2026-03-01' }, { id: 9, recorded_on: null }];
  assert.equal(newestRecording(recs).id, 5);
  assert.equal(startText({ recording_id: 5, recorded_on: '2026-03-01', study_recording_id: 3 }), '· starts from recording 5 of 2026-03-01 (the study used recording 3)');
  assert.equal(startText({ recording_id: 3, recorded_on: '2025-03-01', study_recording_id: 3 }), '· starts from recording 3 of 2025-03-01 (the study\'s)');
  assert.equal(startText({ recording_id: null }), '· no recording: starts from a zero SD');
});
