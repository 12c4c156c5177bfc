// Matrix views in the manner of matrixviz: one of a controller's matrices (C, A, S, ...),
// its internals named "C[i,j]" (or a vector "h[i]"), as a heat map with a colour scale.
'use strict';

// Blue (negative) - white (0) - red (positive), symmetric around 0.
function lpzHeatColor(v, scale) {
  var u = Math.max(-1, Math.min(1, scale > 0 ? v / scale : 0));
  var r, g, b;
  if (u < 0) { r = 255 * (1 + u); g = 255 * (1 + 0.6 * u); b = 255; } else { r = 255; g = 255 * (1 - 0.8 * u); b = 255 * (1 - u); }
  return 'rgb(' + Math.round(r) + ',' + Math.round(g) + ',' + Math.round(b) + ')';
}

// "C[2,1]" -> {base: "C", index: [2, 1]}; "epsC" -> {base: "epsC", index: []}
function lpzParseName(name) {
  var m = /^([^\[]+)\[([0-9, ]+)\]$/.exec(name);
  if (!m) return {base: name, index: []};
  return {base: m[1], index: m[2].split(',').map(Number)};
}

// The matrices an internals source holds: base name -> [rows, cols].
function lpzMatricesOf(names) {
  var out = {};
  names.forEach(function (n) {
    var p = lpzParseName(n);
    if (p.index.length === 0) return;
    var dims = out[p.base] || [0, 0];
    dims[0] = Math.max(dims[0], p.index[0] + 1);
    dims[1] = Math.max(dims[1], p.index.length > 1 ? p.index[1] + 1 : 1);
    out[p.base] = dims;
  });
  return out;
}

class LpzMatrixView {
  // spec: {id, agent, matrix}
  constructor(app, spec) {
    this.app = app;
    this.id = spec.id;
    this.agent = spec.agent;
    this.matrix = spec.matrix;
    this.source = 'internals:' + spec.agent;
    this.pattern = spec.matrix + '[*]';
    this.latest = null;   // {step, t, channels, values}
    this.error = null;
    this.element = this.build();
  }

  build() {
    var self = this;
    var el = document.createElement('div');
    el.className = 'panel matrix';
    el.id = 'panel-' + this.id;
    el.innerHTML = '<div class="panel-head"><b></b><button class="remove" title="remove this view">&times;</button></div>' +
      '<canvas width="380" height="170"></canvas><div class="message"></div>';
    el.querySelector('b').textContent = this.matrix + '  (' + this.agent + ')';
    el.querySelector('.remove').onclick = function () { self.app.removePanel(self.id); };
    this.canvas = el.querySelector('canvas');
    this.messageLine = el.querySelector('.message');
    return el;
  }

  subscribe() {
    var self = this;
    this.app.request({type: 'subscribe', id: this.id, source: this.source, pattern: this.pattern}).then(function (reply) {
      self.error = reply.ok ? null : reply.message;
      self.messageLine.textContent = self.error || '';
    });
  }

  onValues(msg) {
    this.latest = {step: msg.step, t: msg.sim_time, channels: msg.channels, values: msg.values};
    this.dirty = true;
  }

  // The matrix as rows x cols (row-major), from the latest values and the source's names.
  grid() {
    if (!this.latest) return null;
    var names = this.app.sources[this.source] ? this.app.sources[this.source].names : [];
    var cells = [], rows = 0, cols = 0, self = this;
    this.latest.channels.forEach(function (ch, k) {
      var p = lpzParseName(names[ch] || '');
      if (p.base !== self.matrix || p.index.length === 0) return;
      var i = p.index[0], j = p.index.length > 1 ? p.index[1] : 0;
      rows = Math.max(rows, i + 1); cols = Math.max(cols, j + 1);
      cells.push([i, j, self.latest.values[k]]);
    });
    var values = [];
    for (var i = 0; i < rows; i++) { values.push([]); for (var j = 0; j < cols; j++) values[i].push(0); }
    cells.forEach(function (c) { values[c[0]][c[1]] = c[2]; });
    return {step: this.latest.step, sim_time: this.latest.t, rows: rows, cols: cols, values: values};
  }

  draw() {
    if (!this.dirty) return;
    this.dirty = false;
    var m = this.grid(), c = this.canvas, g = c.getContext('2d'), W = c.width, H = c.height;
    g.fillStyle = '#fcfcfc'; g.fillRect(0, 0, W, H);
    if (!m || m.rows === 0) return;
    var scale = 0, i, j;
    for (i = 0; i < m.rows; i++) for (j = 0; j < m.cols; j++) scale = Math.max(scale, Math.abs(m.values[i][j]));
    var barW = 56, cell = Math.min((W - barW - 10) / m.cols, (H - 10) / m.rows), x0 = 5, y0 = 5;
    g.font = '10px sans-serif'; g.textAlign = 'center'; g.textBaseline = 'middle';
    for (i = 0; i < m.rows; i++) {
      for (j = 0; j < m.cols; j++) {
        g.fillStyle = lpzHeatColor(m.values[i][j], scale);
        g.fillRect(x0 + j * cell, y0 + i * cell, cell - 1, cell - 1);
        if (cell >= 28) { g.fillStyle = '#222'; g.fillText(m.values[i][j].toFixed(2), x0 + (j + 0.5) * cell, y0 + (i + 0.5) * cell); }
      }
    }
    // the colour scale: -max .. 0 .. +max
    var bx = W - barW + 6, bh = H - 20, bar = g.createLinearGradient(0, 10, 0, 10 + bh);  // one fill, not a rectangle per pixel row
    for (var k = 0; k <= 8; k++) bar.addColorStop(k / 8, lpzHeatColor(scale * (1 - 2 * k / 8), scale));
    g.fillStyle = bar;
    g.fillRect(bx, 10, 12, bh);
    g.fillStyle = '#333'; g.textAlign = 'left';
    g.fillText('+' + scale.toPrecision(2), bx + 15, 12);
    g.fillText('0', bx + 15, 10 + bh / 2);
    g.fillText('-' + scale.toPrecision(2), bx + 15, 8 + bh);
  }

  data() {
    var m = this.grid();
    return {id: this.id, agent: this.agent, matrix: this.matrix, error: this.error,
            step: m ? m.step : null, rows: m ? m.rows : 0, cols: m ? m.cols : 0, values: m ? m.values : []};
  }
}
