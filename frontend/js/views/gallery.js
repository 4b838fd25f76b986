// Gallery view: the papers' figures reproduced by examples/paper_NNN.py, read from the static
// files in frontend/gallery/ (no analysis request), each with caption, source, parameters and a button
// that opens the same case in the main views; and the table of the papers' numbers against DMF Lab's.

import { DataTable, PlotPanel } from '../components.js';
import { clear, h } from '../dom.js';
import { galleryPanelFigure, openHref, parameterList, tableRows } from '../figures/gallery.js';
import { scaffold } from './common.js';

export const GALLERY_OPTIONS = { paper: { type: 'str', default: '000' } };

const BASE = 'gallery/';

async function getJSON(path) {
  const r = await fetch(BASE + path, { headers: { Accept: 'application/json' } });
  if (!r.ok) throw new Error(`${path}: HTTP ${r.status}`);
  return r.json();
}

export function mountGalleryView(root, ctx) {
  const v = scaffold(root, ctx, 'gallery', {
    title: 'Validation gallery',
    help: 'The papers\u2019 figures reproduced with DMF Lab (examples/paper_NNN.py) and each number the papers report next to DMF Lab\u2019s value (docs/gallery.md).',
  });
  const picker = h('div.gallery-papers', { role: 'group', 'aria-label': 'paper' });
  v.controls.append(picker);
  const table = new DataTable({ caption: 'Paper against DMF Lab', exportName: () => `dmflab-gallery-${v.opts.paper}` });
  const figs = h('div.gallery-figures');
  v.body.append(figs, table.el);
  let index = null;
  let loading = null;
  const panels = [];
  const cache = {};

  function renderPicker() {
    clear(picker);
    const papers = [...new Set(index.rows.map((r) => r.paper))].sort();
    for (const p of papers) {
      const meta = index.papers.find((x) => x.paper === p);
      picker.append(h('button.btn.btn-small', {
        type: 'button', 'aria-pressed': String(p === v.opts.paper), dataset: { paper: p },
        title: meta ? meta.title : 'placeholder: not reproduced yet',
        onclick: () => { v.setOpt('paper', p); render(); },
      }, meta ? p : `${p} (later)`));
    }
  }

  function figureCard(fig) {
    const head = h('div.gallery-head', {},
      h('h3.gallery-title', { text: `${fig.paper_figure}: ${fig.title}` }),
      h('a.btn.btn-small.gallery-open', { href: openHref(fig), title: 'open this case in the main views' }, `Open in ${fig.open.view} view`));
    const meta = h('div.gallery-meta', {},
      h('p.gallery-caption', { text: fig.caption }),
      h('p.muted', {}, h('strong', { text: 'Source: ' }), fig.source),
      h('p.muted', {}, h('strong', { text: 'Model: ' }), `${fig.preset} · ${parameterList(fig).join(', ')} · analysis: ${fig.analysis}`),
      fig.notes ? h('p.muted', { text: fig.notes }) : null);
    const grid = h('div.gallery-grid');
    for (const [i, panel] of fig.panels.entries()) {
      const pp = new PlotPanel({ title: '', exportName: () => `dmflab-${fig.id}-${i + 1}`, height: 320 });
      grid.append(pp.el);
      panels.push(pp);
      pp.render(galleryPanelFigure(panel, { uirevision: `${fig.id}-${i}` }));
    }
    return h('article.gallery-card', { dataset: { figure: fig.id } }, head, meta, grid);
  }

  async function render() {
    if (!index) return;
    renderPicker();
    const paper = v.opts.paper;
    table.render([
      { key: 'figure', label: 'figure' }, { key: 'quantity', label: 'quantity' }, { key: 'paper', label: 'paper reports' },
      { key: 'dmflab', label: 'DMF Lab' }, { key: 'tolerance', label: 'tolerance' }, { key: 'status', label: 'status' },
      { key: 'note', label: 'note' },
    ], tableRows(index, paper));
    clear(figs);
    panels.length = 0;
    const meta = index.papers.find((x) => x.paper === paper);
    if (!meta) {
      figs.append(h('p.muted', { text: `Paper ${paper}: not reproduced yet (placeholder — see docs/gallery.md).` }));
      return;
    }
    try {
      cache[paper] = cache[paper] || await getJSON(meta.file);
      if (v.opts.paper !== paper) return;
      const doc = cache[paper];
      figs.append(h('p.muted', { text: `${doc.title} — ${doc.mode} mode, ${doc.elapsed_s} s, DMF Lab ${doc.dmflab_version}` }));
      for (const fig of doc.figures) figs.append(figureCard(fig));
      v.ok();
    } catch (err) { v.box.show(`Cannot load the gallery of paper ${paper}: ${err.message}`); }
  }

  function activate() {
    if (index) { render(); return; }
    loading = loading || getJSON('table.json').then((t) => { index = t; render(); })
      .catch((err) => { loading = null; v.box.show(`Cannot load the gallery: ${err.message}`); });
  }

  return { activate, modelChanged() {}, resize() { for (const p of panels) p.resize(); } };
}
