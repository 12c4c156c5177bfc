// The viewer's page: one WebSocket to the viewer process (protocol in docs/viewer.md),
// the 3D scene, the head-up display, plots, matrix views, parameters, replay controls,
// the record button, the keys, and the hooks tests and `lpz_log render` use
// (window.lpz, window.lpzRender).
/* global THREE, LpzScene, LpzPlotPanel, LpzMatrixView, LpzParams, lpzMatricesOf */
'use strict';

var LPZ_KEYS = [
  ['1 / o', 'orbit camera: drag to turn, right-drag to pan, wheel to zoom'],
  ['2 / f', 'follow the robot'],
  ['3 / t', 'TV camera: stays put, aims at the robot'],
  ['n / N', 'next / previous robot to watch'],
  ['space', 'play / pause (replay)'],
  ['+ / -', 'replay faster / slower'],
  ['\u2190 / \u2192', 'step back / forward (replay, paused)'],
  ['r', 'record the view to a .webm file (again: stop and save)'],
  ['s', 'shadows on / off'],
  ['h / ?', 'this help'],
];
var LPZ_SPEEDS = [0.1, 0.25, 0.5, 1, 2, 4, 8, 16];
var LPZ_PANEL_INTERVAL_MS = 100;

class LpzApp {
  constructor() {
    var q = new URLSearchParams(location.search);
    // Render mode (lpz_log render): the canvas fills the window, no panels, and the page draws only
    // inside lpzRender, the camera smoothing advancing 1/fps of recorded time per call.
    this.renderView = q.get('render') === '1' || q.get('view') === 'render';
    this.renderFps = Number(q.get('fps')) || 25;
    this.startCamera = {mode: q.get('camera') || 'orbit', robot: q.get('robot') || null};
    this.continuous = q.get('continuous') === '1';  // draw every animation frame (benchmarks)
    document.body.classList.toggle('render-view', this.renderView);
    this.sources = {};       // "internals:sox0" -> {names, interval}
    this.panels = {};        // id -> LpzPlotPanel | LpzMatrixView
    this.panelCount = 0;
    this.seq = 1;
    this.pending = {};       // seq -> resolve(reply)
    this.frameWaiters = [];  // {step, resolve}
    this.hello = null;
    this.mode = null;
    this.control = false;
    this.frame = null;       // the newest frame applied
    this.frameOwners = [];   // who a binary frame's entries are, by index (the viewer's "owners" message)
    this.status = null;
    this.robotMessages = {};
    this.events = [];
    this.errors = [];
    this.autoPanels = {};
    this.speed = 1;
    this.playing = false;
    this.recorder = null;
    this.lastRecording = null;
    this.fps = {count: 0, since: performance.now(), value: 0, updates: 0, updatesValue: 0, drawnStep: null};
    this.framesDrawn = 0;
    this.dirty = true;

    // A render is not drawn against the clock: it gets the high quality unless told otherwise.
    this.scene = new LpzScene(document.getElementById('view'), q.get('quality') || (this.renderView ? 'high' : null));
    var self = this;
    this.scene.controls.addEventListener('change', function () { self.dirty = true; });
    this.params = new LpzParams(this, document.getElementById('params'));
    this.buildControls();
    this.fitView();
    window.addEventListener('resize', function () { if (!self.fixedSize) self.fitView(); });
    document.addEventListener('keydown', function (e) { self.onKey(e); });
    window.addEventListener('error', function (e) { self.errors.push(String(e.message)); });
    this.lastTick = performance.now();
    if (!this.renderView) requestAnimationFrame(function tick(now) { self.tick(now); requestAnimationFrame(tick); });
    this.ready = new Promise(function (resolve, reject) { self.resolveReady = resolve; self.rejectReady = reject; });
    this.readyTimer = setTimeout(function () { self.fail('no hello and first frame from the viewer within 30 s'); }, 30000);
    if (q.get('nows') !== '1') this.connect(); else this.setConnection('no viewer: fed by the page itself');
  }

  // ---- connection -------------------------------------------------------------
  connect() {
    var self = this;
    var ws = new WebSocket((location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws');
    ws.binaryType = 'arraybuffer';  // frames come binary (frame.js), everything else as JSON
    this.ws = ws;
    this.setConnection('connecting');
    ws.onopen = function () {
      self.setConnection('connected');
      Object.keys(self.panels).forEach(function (id) { self.panels[id].subscribe(); });
    };
    ws.onmessage = function (e) {
      var msg;
      if (e.data instanceof ArrayBuffer) {
        try { msg = lpzDecodeFrame(e.data, self.frameOwners); } catch (err) { self.showError('the viewer sent a bad frame: ' + err.message); return; }
        return self.handle(msg);
      }
      try { msg = JSON.parse(e.data); } catch (err) { self.showError('the viewer sent a message that is not JSON: ' + err); return; }
      self.handle(msg);
    };
    ws.onclose = function () {
      self.setConnection('disconnected: retrying');
      Object.keys(self.pending).forEach(function (s) { self.pending[s]({ok: false, message: 'disconnected from the viewer'}); });
      self.pending = {};
      setTimeout(function () { self.connect(); }, 1000);
    };
  }

  send(msg) {
    if (this.ws && this.ws.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(msg));
  }

  // Sends a message with a fresh seq; resolves with the viewer's reply.
  request(msg) {
    var self = this;
    msg.seq = this.seq++;
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return Promise.resolve({ok: false, message: 'not connected to the viewer'});
    return new Promise(function (resolve) { self.pending[msg.seq] = resolve; self.send(msg); });
  }

  setConnection(text) {
    this.connection = text;
    document.getElementById('connection').textContent = text;
    document.getElementById('connection').classList.toggle('ok', text === 'connected');
    document.getElementById('connection').classList.toggle('bad', text !== 'connected');
  }

  // ---- messages from the viewer -------------------------------------------------
  handle(msg) {
    switch (msg.type) {
      case 'hello': return this.onHello(msg);
      case 'robot':
        this.robotMessages[msg.description.robot_id] = msg;
        this.scene.setRobot(msg.description, msg.geometry);
        this.refreshRobotSelect();
        this.dirty = true;
        return;
      case 'world': this.scene.setWorld(msg.geometry); this.dirty = true; return;
      case 'frame': return this.onFrame(msg);
      case 'owners': this.frameOwners = msg.owners; return;
      case 'status':
        this.status = msg;
        if (msg.replay) this.onReplayState(msg.replay);
        return this.drawStatus();
      case 'source': return this.onSource(msg);
      case 'values': return this.onValues(msg);
      case 'params': return this.params.update(msg);
      case 'reply': {
        var resolve = this.pending[msg.seq];
        delete this.pending[msg.seq];
        if (resolve) resolve(msg);
        return;
      }
      case 'event': return this.onEvent(msg);
      case 'error': return this.showError(msg.message);
      default: return;  // newer viewers may send more; this page ignores what it does not know
    }
  }

  onHello(msg) {
    this.hello = msg;
    this.mode = msg.mode;
    this.control = !!msg.control;
    document.getElementById('experiment').textContent = msg.experiment || '';
    document.getElementById('mode').textContent = msg.mode + (this.control ? '' : ', read-only');
    document.getElementById('params-note').textContent = this.control ? '' :
      'read-only: start the viewer with --control to change parameters';
    this.params.setControl(this.control);
    var replay = document.getElementById('replay');
    replay.style.display = msg.mode === 'replay' ? '' : 'none';
    if (msg.replay) {
      var seek = document.getElementById('seek');
      seek.min = msg.replay.first_step; seek.max = msg.replay.last_step;
      seek.step = msg.replay.control_interval || 1;
    }
    if (msg.mode === 'replay') document.getElementById('rtf').textContent = 'replay ' + this.speed + 'x';
    (msg.warnings || []).forEach(function (w) { this.onEvent({source: 'viewer', kind: 'warning', text: w}); this.showNotice('warning: ' + w); }, this);
    this.playing = msg.mode === 'replay' ? !!msg.playing : true;
    this.drawPlayButton();
    this.checkReady();
  }

  // Ready once the hello and the first frame are in: the viewer sends robots and worlds before frames.
  checkReady() {
    if (!this.hello || !this.frame || !this.resolveReady) return;
    clearTimeout(this.readyTimer);
    var robot = this.startCamera.robot;
    if (robot && !this.scene.robots[robot]) return this.fail('unknown robot ' + robot + ' (known: ' + this.scene.robotIds().join(', ') + ')');
    this.setCamera(this.startCamera.mode, robot || undefined);
    this.resolveReady(this.hello);
    this.resolveReady = null;
  }

  fail(text) {
    window.lpzError = text;
    this.showError(text);
    if (this.rejectReady) { this.rejectReady(new Error(text)); this.rejectReady = this.resolveReady = null; }
  }

  // The replay's own account of playing and speed (another page may have changed them).
  onReplayState(r) {
    if (typeof r.playing === 'boolean' && r.playing !== this.playing) { this.playing = r.playing; this.drawPlayButton(); }
    if (typeof r.speed === 'number' && r.speed !== this.speed && document.activeElement !== document.getElementById('speed')) {
      this.speed = r.speed;
      var select = document.getElementById('speed');
      if (!Array.prototype.some.call(select.options, function (o) { return Number(o.value) === r.speed; })) {
        var o = document.createElement('option'); o.value = String(r.speed); o.textContent = r.speed + 'x'; select.appendChild(o);
      }
      select.value = String(r.speed);
    }
  }

  onFrame(msg) {
    this.frame = msg;
    this.framesReceived = (this.framesReceived || 0) + 1;
    this.scene.applyFrame(msg);
    this.dirty = true;
    this.drawClock();
    if (this.mode === 'replay' && document.activeElement !== document.getElementById('seek')) document.getElementById('seek').value = msg.step;
    var still = [];
    this.frameWaiters.forEach(function (w) { if (w.step === msg.step || (w.seq !== undefined && msg.seq === w.seq)) w.resolve(msg); else still.push(w); });
    this.frameWaiters = still;
    this.checkReady();
  }

  onSource(msg) {
    this.sources[msg.source] = {names: msg.names || [], interval: msg.interval || 1};
    var self = this;
    Object.keys(this.panels).forEach(function (id) { if (self.panels[id].fillSources) self.panels[id].fillSources(); });
    this.refreshMatrixSelect();
    if (!this.renderView) this.addDefaultPanels(msg.source);
  }

  // What a researcher wants first: the first robot's sensors and motors, its controller's C.
  addDefaultPanels(source) {
    var kind = source.split(':')[0];
    if ((kind === 'sensors' || kind === 'motors') && !this.autoPanels[kind]) {
      this.autoPanels[kind] = true;
      this.addPanel(source, '*');
    }
    if (kind === 'internals' && !this.autoPanels.matrix) {
      var matrices = lpzMatricesOf(this.sources[source].names);
      var name = matrices.C ? 'C' : Object.keys(matrices)[0];
      if (name) { this.autoPanels.matrix = true; this.addMatrix(source.slice('internals:'.length), name); }
    }
  }

  onValues(msg) {
    var self = this;
    if (msg.id !== undefined) {
      if (this.panels[msg.id]) this.panels[msg.id].onValues(msg);
      return;
    }
    Object.keys(this.panels).forEach(function (id) { if (self.panels[id].source === msg.source) self.panels[id].onValues(msg); });
  }

  onEvent(msg) {
    this.events.push(msg);
    if (this.events.length > 100) this.events.shift();
    var li = document.createElement('li');
    li.textContent = (msg.step !== undefined ? 'step ' + msg.step + ' ' : '') + (msg.source || '') + ' ' + (msg.kind || '') + ': ' + (msg.text || '');
    var list = document.getElementById('events');
    list.insertBefore(li, list.firstChild);
    while (list.children.length > 30) list.removeChild(list.lastChild);
  }

  showError(text) {
    this.errors.push(text);
    this.showNotice(text);
  }

  showNotice(text) {
    var toast = document.getElementById('toast');
    toast.textContent = text;
    toast.style.display = '';
    clearTimeout(this.toastTimer);
    this.toastTimer = setTimeout(function () { toast.style.display = 'none'; }, 6000);
  }

  // ---- head-up display ------------------------------------------------------------
  drawClock() {
    var f = this.frame;
    if (!f) return;
    document.getElementById('step').textContent = f.step;
    document.getElementById('simtime').textContent = Number(f.sim_time).toFixed(2) + ' s';
  }

  drawStatus() {
    var s = this.status, rtf = '';
    (s.sims || []).forEach(function (sim) {
      var r = sim.realtime_factor;
      rtf += (rtf ? ', ' : '') + (r === undefined || r === null ? '?' : Number(r).toFixed(2) + 'x') + (s.sims.length > 1 ? ' ' + sim.id : '');
    });
    document.getElementById('rtf').textContent = this.mode === 'replay' ? 'replay ' + this.speed + 'x' : (rtf ? rtf + ' real time' : '-');
    var drive = document.getElementById('drive');
    drive.innerHTML = '';
    (s.drive || []).forEach(function (d) {
      var li = document.createElement('li');
      li.className = d.state;
      li.textContent = d.robot + ' \u2190 ' + (d.agent || 'nobody') + (d.state !== 'driven' ? ' (' + d.state + ')' : '');
      drive.appendChild(li);
    });
  }

  // ---- panels -------------------------------------------------------------------
  sourceNames() { return Object.keys(this.sources).sort(); }

  addPanel(source, pattern, window) {
    var id = 'plot' + (++this.panelCount);
    var panel = new LpzPlotPanel(this, {id: id, source: source, pattern: pattern, window: window});
    this.panels[id] = panel;
    document.getElementById('plots').appendChild(panel.element);
    panel.subscribe();
    return id;
  }

  addMatrix(agent, matrix) {
    var id = 'matrix' + (++this.panelCount);
    var view = new LpzMatrixView(this, {id: id, agent: agent, matrix: matrix});
    this.panels[id] = view;
    document.getElementById('matrices').appendChild(view.element);
    view.subscribe();
    return id;
  }

  removePanel(id) {
    var p = this.panels[id];
    if (!p) return;
    this.send({type: 'unsubscribe', id: id});
    p.element.remove();
    delete this.panels[id];
  }

  setParam(owner, name, value) {
    return this.request({type: 'set_param', owner: owner, name: name, value: value});
  }

  // ---- replay -------------------------------------------------------------------
  play() { this.playing = true; this.send({type: 'play'}); this.drawPlayButton(); }
  pause() { this.playing = false; this.send({type: 'pause'}); this.drawPlayButton(); }
  setSpeed(v) {
    this.speed = v;
    document.getElementById('speed').value = String(v);
    if (this.mode === 'replay') document.getElementById('rtf').textContent = 'replay ' + v + 'x';
    this.send({type: 'speed', value: v});
  }
  stepSpeed(dir) {
    var i = LPZ_SPEEDS.indexOf(this.speed);
    if (i < 0) i = 3;
    this.setSpeed(LPZ_SPEEDS[Math.max(0, Math.min(LPZ_SPEEDS.length - 1, i + dir))]);
  }
  drawPlayButton() { document.getElementById('play').textContent = this.playing ? '\u23f8' : '\u25b6'; }

  // Shows step k; resolves with the frame drawn (the viewer answers a seek with step k's frame).
  seek(step) {
    var self = this;
    step = Math.round(step);
    var waiter;
    var frame = new Promise(function (resolve, reject) {
      waiter = {step: step, resolve: resolve};
      self.frameWaiters.push(waiter);
      setTimeout(function () {
        var i = self.frameWaiters.indexOf(waiter);
        if (i >= 0) { self.frameWaiters.splice(i, 1); reject(new Error('no frame of step ' + step + ' came within 10 s of the seek')); }
      }, 10000);
    });
    var received = this.framesReceived || 0;
    return this.request({type: 'seek', step: step}).then(function (reply) {
      if (!reply.ok) throw new Error('seek to step ' + step + ' refused: ' + reply.message);
      // The viewer sends step k's frame before its reply; a frame that came meanwhile is it.
      var i = self.frameWaiters.indexOf(waiter);
      if (i >= 0 && (self.framesReceived || 0) > received) { self.frameWaiters.splice(i, 1); return self.frame; }
      return frame;
    });
  }

  // ---- camera -------------------------------------------------------------------
  setCamera(mode, robot) {
    this.scene.setCameraMode(mode, robot);
    ['orbit', 'follow', 'tv'].forEach(function (m) { document.getElementById('cam-' + m).classList.toggle('on', m === mode); });
    document.getElementById('robot').value = this.scene.target || '';
    this.dirty = true;
  }

  refreshRobotSelect() {
    var select = document.getElementById('robot'), ids = this.scene.robotIds(), self = this;
    if (select.options.length === ids.length) return;
    select.innerHTML = '';
    ids.forEach(function (id) {
      var o = document.createElement('option');
      o.value = o.textContent = id;
      select.appendChild(o);
    });
    select.value = this.scene.target || '';
    select.onchange = function () { self.setCamera(self.scene.mode, select.value); };
  }

  refreshMatrixSelect() {
    var select = document.getElementById('matrix-source');
    select.innerHTML = '';
    var self = this;
    this.sourceNames().forEach(function (s) {
      if (s.indexOf('internals:') !== 0) return;
      Object.keys(lpzMatricesOf(self.sources[s].names)).forEach(function (m) {
        var o = document.createElement('option');
        o.value = s.slice('internals:'.length) + '|' + m;
        o.textContent = m + ' (' + s.slice('internals:'.length) + ')';
        select.appendChild(o);
      });
    });
  }

  // ---- record -------------------------------------------------------------------
  toggleRecording() { return this.recorder ? this.stopRecording() : this.startRecording(); }

  startRecording() {
    var stream = this.scene.canvas.captureStream(25);
    var type = MediaRecorder.isTypeSupported('video/webm;codecs=vp8') ? 'video/webm;codecs=vp8' : 'video/webm';
    var rec = new MediaRecorder(stream, {mimeType: type, videoBitsPerSecond: 4e6});
    var chunks = [];
    rec.ondataavailable = function (e) { if (e.data && e.data.size) chunks.push(e.data); };
    rec.chunks = chunks;
    rec.start(250);
    this.recorder = rec;
    document.getElementById('record').classList.add('on');
    document.getElementById('record').textContent = '\u25a0 stop';
    return Promise.resolve({recording: true});
  }

  stopRecording() {
    var rec = this.recorder, self = this;
    this.recorder = null;
    document.getElementById('record').classList.remove('on');
    document.getElementById('record').textContent = '\u25cf rec';
    return new Promise(function (resolve) {
      rec.onstop = function () {
        var blob = new Blob(rec.chunks, {type: 'video/webm'});
        var name = 'lpz-' + ((self.hello && self.hello.experiment) || 'view') + '-' + new Date().toISOString().replace(/[:.]/g, '-') + '.webm';
        var a = document.createElement('a');
        a.href = URL.createObjectURL(blob);
        a.download = name;
        document.body.appendChild(a);
        a.click();
        a.remove();
        self.lastRecording = {name: name, bytes: blob.size, type: blob.type};
        resolve(self.lastRecording);
      };
      rec.stop();
    });
  }

  // ---- page controls and keys -------------------------------------------------------
  buildControls() {
    var self = this, $ = function (id) { return document.getElementById(id); };
    $('cam-orbit').onclick = function () { self.setCamera('orbit'); };
    $('cam-follow').onclick = function () { self.setCamera('follow'); };
    $('cam-tv').onclick = function () { self.setCamera('tv'); };
    $('record').onclick = function () { self.toggleRecording(); };
    $('help-button').onclick = function () { self.toggleHelp(); };
    $('help').onclick = function () { self.toggleHelp(false); };
    $('play').onclick = function () { if (self.playing) self.pause(); else self.play(); };
    var speed = $('speed');
    LPZ_SPEEDS.forEach(function (v) { var o = document.createElement('option'); o.value = String(v); o.textContent = v + 'x'; speed.appendChild(o); });
    speed.value = '1';
    speed.onchange = function () { self.setSpeed(Number(speed.value)); };
    $('seek').onchange = function () { self.seek(Number($('seek').value)).catch(function (e) { self.showError(String(e.message)); }); };
    $('add-plot').onclick = function () {
      var names = self.sourceNames();
      self.addPanel(names[0] || 'sensors:', '*');
    };
    $('add-matrix').onclick = function () {
      var v = $('matrix-source').value;
      if (v) self.addMatrix(v.split('|')[0], v.split('|')[1]);
    };
    var keys = $('help-keys');
    LPZ_KEYS.forEach(function (k) {
      var tr = document.createElement('tr');
      tr.innerHTML = '<td class="key"></td><td></td>';
      tr.firstChild.textContent = k[0];
      tr.lastChild.textContent = k[1];
      keys.appendChild(tr);
    });
    this.setCamera('orbit');
  }

  toggleHelp(show) {
    var help = document.getElementById('help');
    if (show === undefined) show = help.style.display === 'none';
    help.style.display = show ? '' : 'none';
  }

  onKey(e) {
    var tag = (e.target && e.target.tagName) || '';
    if (tag === 'INPUT' || tag === 'SELECT' || tag === 'TEXTAREA' || e.ctrlKey || e.metaKey || e.altKey) return;
    var k = e.key, handled = true;
    if (k === '1' || k === 'o') this.setCamera('orbit');
    else if (k === '2' || k === 'f') this.setCamera('follow');
    else if (k === '3' || k === 't') this.setCamera('tv');
    else if (k === 'n' || k === 'N') { this.scene.nextTarget(k === 'N' ? -1 : 1); this.setCamera(this.scene.mode); }
    else if (k === 'h' || k === '?') this.toggleHelp();
    else if (k === 'Escape') this.toggleHelp(false);
    else if (k === 'r') this.toggleRecording();
    else if (k === 's') { this.scene.setShadows(!this.scene.renderer.shadowMap.enabled); this.dirty = true; }
    else if (k === ' ' && this.mode === 'replay') { if (this.playing) this.pause(); else this.play(); }
    else if ((k === '+' || k === '=') && this.mode === 'replay') this.stepSpeed(1);
    else if (k === '-' && this.mode === 'replay') this.stepSpeed(-1);
    else if ((k === 'ArrowLeft' || k === 'ArrowRight') && this.mode === 'replay' && this.frame) {
      var interval = (this.hello.replay && this.hello.replay.control_interval) || 1;
      this.pause();
      this.seek(this.frame.step + (k === 'ArrowLeft' ? -10 : 10) * interval).catch(function () {});
    } else handled = false;
    if (handled) e.preventDefault();
  }

  // ---- drawing --------------------------------------------------------------------
  fitView() {
    var view = document.getElementById('view');
    this.scene.resize(Math.max(320, view.clientWidth), Math.max(240, view.clientHeight));
    this.dirty = true;
  }

  resizeTo(width, height) {
    this.fixedSize = true;
    this.scene.resize(width, height);
    this.dirty = true;
  }

  tick(now) {
    var dt = Math.min(0.25, (now - this.lastTick) / 1000);
    this.lastTick = now;
    var moving = this.scene.mode !== 'orbit';
    if (this.dirty || moving || this.continuous || this.recorder) {  // a recording gets every frame
      this.dirty = false;
      this.scene.render(dt);
      this.framesDrawn++;
      this.fps.count++;
      if (this.frame && this.frame.step !== this.fps.drawnStep) { this.fps.drawnStep = this.frame.step; this.fps.updates++; }
    }
    // Plots and matrices redraw at most 10 times a second (guilogger's pace): each redraw makes the
    // browser paint and composite the side panel again, work a page drawn by the CPU needs for the 3D view.
    if (!(now - this.panelsDrawn < LPZ_PANEL_INTERVAL_MS)) {
      this.panelsDrawn = now;
      var self = this;
      Object.keys(this.panels).forEach(function (id) { self.panels[id].draw(); });
    }
    if (now - this.fps.since >= 1000) {
      var secs = (now - this.fps.since) / 1000;
      this.fps.value = this.fps.count / secs;
      this.fps.updatesValue = this.fps.updates / secs;
      this.fps.count = this.fps.updates = 0;
      this.fps.since = now;
      document.getElementById('fps').textContent = this.fps.value.toFixed(0);
    }
  }

  // ---- hooks ----------------------------------------------------------------------
  state() {
    var panels = {}, matrices = {}, self = this;
    Object.keys(this.panels).forEach(function (id) {
      var p = self.panels[id];
      if (p instanceof LpzMatrixView) matrices[id] = p.data(); else panels[id] = p.data();
    });
    var scene = this.scene.snapshot();
    return {
      connection: this.connection, mode: this.mode, control: this.control, experiment: this.hello && this.hello.experiment,
      step: this.frame ? this.frame.step : null, sim_time: this.frame ? this.frame.sim_time : null,
      playing: this.playing, speed: this.speed,
      robots: scene.robots, worlds: scene.worlds, camera: scene.camera,
      hud: {step: document.getElementById('step').textContent, sim_time: document.getElementById('simtime').textContent,
            rtf: document.getElementById('rtf').textContent,
            drive: Array.prototype.map.call(document.querySelectorAll('#drive li'), function (li) { return li.textContent; })},
      sources: this.sources, panels: panels, matrices: matrices, params: this.params.data(),
      events: this.events.slice(-20), errors: this.errors.slice(),
      recording: !!this.recorder, last_recording: this.lastRecording,
      quality: this.scene.quality, fps: this.fps.value, updates_per_s: this.fps.updatesValue, frames_drawn: this.framesDrawn,
      help_shown: document.getElementById('help').style.display !== 'none',
    };
  }
}

var lpzApp = new LpzApp();

// Hooks for tests, benchmarks and `lpz_log render` (documented in docs/viewer.md).
window.lpz = {
  state: function () { return lpzApp.state(); },
  panel: function (id) { return lpzApp.panels[id] ? lpzApp.panels[id].data() : null; },
  addPanel: function (source, pattern, window) { return lpzApp.addPanel(source, pattern, window); },
  addMatrix: function (agent, matrix) { return lpzApp.addMatrix(agent, matrix); },
  removePanel: function (id) { lpzApp.removePanel(id); },
  setParam: function (owner, name, value) { return lpzApp.setParam(owner, name, value); },
  seek: function (step) { return lpzApp.seek(step).then(function (f) { return {step: f.step, sim_time: f.sim_time}; }); },
  play: function () { lpzApp.play(); },
  pause: function () { lpzApp.pause(); },
  speed: function (v) { lpzApp.setSpeed(v); },
  camera: function (mode, robot) { lpzApp.setCamera(mode, robot); },
  record: function () { return lpzApp.toggleRecording(); },
  // A server message handed to the page directly (benchmarks without a viewer process).
  feed: function (msg) { lpzApp.handle(msg); },
};

// Draws exactly step `step` (replay: seeks there; opts may set camera, robot, width, height)
// and resolves once the canvas shows it: {step, sim_time}. Camera smoothing advances one
// video frame (1/fps) per call, so a video pans as the live page does, the same everywhere.
window.lpzReady = lpzApp.ready;
window.lpzRender = function (step, opts) {
  opts = opts || {};
  if (opts.width && opts.height && (opts.width !== lpzApp.scene.canvas.width || opts.height !== lpzApp.scene.canvas.height)) {
    lpzApp.resizeTo(opts.width, opts.height);
  }
  if (opts.camera && (opts.camera !== lpzApp.scene.mode || (opts.robot && opts.robot !== lpzApp.scene.target))) {
    lpzApp.setCamera(opts.camera, opts.robot);
    lpzApp.lastRenderTime = undefined;
  }
  if (lpzApp.playing && lpzApp.mode === 'replay') lpzApp.pause();
  var ready = lpzApp.frame && lpzApp.frame.step === step ? Promise.resolve(lpzApp.frame) : lpzApp.seek(step);
  return ready.then(function (frame) {
    var dt = lpzApp.lastRenderTime === undefined ? Infinity : 1 / lpzApp.renderFps;
    lpzApp.lastRenderTime = frame.sim_time;
    lpzApp.scene.render(dt);
    lpzApp.framesDrawn++;
    return {step: frame.step, sim_time: frame.sim_time};
  });
};
