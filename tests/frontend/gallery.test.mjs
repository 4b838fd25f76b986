import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import test from 'node:test';
import { galleryPanelFigure, openHref, parameterList, tableRows } from '../../frontend/js/figures/gallery.js';

const panel = {
  title: '800 rpm', x_label: 'θ_secondary − θ_primary [°]', y_label: 'torque into secondary [N·m]',
  series: [
    { label: 'μ = 0.08', x: [0, 1, 2], y: [1, 2, 3], style: 'line' },
    { label: 'μ = 0', x: [0, 1, 2], y: [1, 1, 1], style: 'dashed' },
    { label: 'fit', x: [0, 2], y: [0, 4], style: 'markers' },
  ],
};

test('galleryPanelFigure draws every series with its style and the panel\'s axis titles', () => {
  const fig = galleryPanelFigure(panel, { uirevision: 'a' });
  assert.equal(fig.data.length, 3);
  assert.deepEqual(fig.data.map((d) => d.name), ['μ = 0.08', 'μ = 0', 'fit']);
  assert.equal(fig.data[0].line.dash, 'solid');
  assert.equal(fig.data[1].line.dash, 'dash');
  assert.equal(fig.data[2].mode, 'markers');
  assert.notEqual(fig.data[0].line.color, fig.data[1].line.color);
  assert.equal(fig.layout.xaxis.title.text, panel.x_label);
  assert.equal(fig.layout.yaxis.title.text, panel.y_label);
  assert.equal(fig.layout.uirevision, 'a');
});

test('openHref uses the example\'s link and falls back to the preset', () => {
  assert.equal(openHref({ open: { view: 'orders', href: '#/orders?preset=x&orders=2' } }), '#/orders?preset=x&orders=2');
  assert.equal(openHref({ preset: 'arc-spring-5-mass', open: { view: 'hysteresis', href: 'javascript:alert(1)' } }),
    '#/hysteresis?preset=arc-spring-5-mass');
  assert.deepEqual(parameterList({ parameters: { speed: 800, joint_angle: 15 } }), ['joint_angle = 15', 'speed = 800']);
  assert.deepEqual(parameterList({ parameters: {} }), ['preset defaults']);
});

test('tableRows shows paper and DMF Lab values with units and marks known failures', () => {
  const table = {
    rows: [
      { paper: '000', figure: 'Fig 5', quantity: 'peak', paper_value: 400, paper_text: 'at 400 rpm', unit: 'rpm', value: 475,
        tolerance_text: '300 … 500 rpm', status: 'pass', expected: 'pass', note: '' },
      { paper: '000', figure: 'Fig 9a', quantity: 'μ effect', paper_value: null, paper_text: 'quite small', unit: '-', value: 0.3326,
        tolerance_text: '0 … 0.2 -', status: 'fail', expected: 'fail', note: 'known' },
      { paper: '002', figure: 'Table 4', quantity: 'units', paper_value: null, paper_text: 'no units', unit: '', value: null,
        tolerance_text: 'not checked', status: 'info', expected: 'pass', note: '' },
    ],
  };
  const rows = tableRows(table, '000');
  assert.equal(rows.length, 2);
  assert.equal(rows[0].paper, '400 rpm');
  assert.equal(rows[0].dmflab, '475 rpm');
  assert.equal(rows[1].paper, 'quite small');
  assert.equal(rows[1].dmflab, '0.333');
  assert.equal(rows[1].status, 'fail (known)');
  assert.equal(tableRows(table, '002')[0].status, 'not checked');
  assert.equal(tableRows(table).length, 3);
});

test('the committed gallery files draw: every panel of every paper has titled axes with units', () => {
  const index = JSON.parse(readFileSync(new URL('../../frontend/gallery/table.json', import.meta.url)));
  assert.ok(index.rows.some((r) => r.paper === '003'), 'the 003 rows are listed');
  for (const p of index.papers) {
    const doc = JSON.parse(readFileSync(new URL(`../../frontend/gallery/${p.file}`, import.meta.url)));
    assert.ok(doc.figures.length >= 3);
    for (const fig of doc.figures) {
      assert.ok(openHref(fig).startsWith(`#/${fig.open.view}?preset=`));
      for (const pan of fig.panels) {
        const f = galleryPanelFigure(pan);
        assert.ok(f.data.length >= 1);
        assert.match(f.layout.xaxis.title.text, /\[.+\]/);
        assert.match(f.layout.yaxis.title.text, /\[.+\]/);
        for (const d of f.data) assert.ok(d.x.length === d.y.length && d.x.length <= 401);
      }
    }
  }
});
