// The 3D scene: robots and worlds built from their geometry messages, moved by frames,
// IR rays coloured by their sensor value, and the camera modes of LpzRobots' window
// (orbit with the mouse, follow a robot, TV: a fixed camera aiming at a robot), all
// moves smoothed. The sim's frame is used as is: z is up (camera.up = +z).
/* global THREE */
'use strict';

var LPZ_STATIC_BODY = 4294967295;

// IR value 0 (nothing in range) .. 1 (touching): dim blue -> yellow -> red, as in the seed's figures.
function lpzRayColor(value) {
  var v = Math.max(0, Math.min(1, value || 0));
  var c = new THREE.Color();
  if (v < 0.5) c.setRGB(0.25 + 1.5 * v, 0.35 + 1.1 * v, 0.9 - 1.4 * v);
  else c.setRGB(1.0, 0.9 - 1.6 * (v - 0.5), 0.2 - 0.4 * (v - 0.5));
  return c;
}

// Quality of the drawing: 'high' (antialiasing, per-pixel light) or 'low' (per-vertex light,
// cheap on a software renderer such as headless Chromium's). ?quality=high|low on the page;
// without it: low where WebGL runs on the CPU, else high.
var LPZ_QUALITY = {high: true};
// WebGL drawn on the CPU (SwiftShader in headless Chromium, llvmpipe in a VM): draw cheaply there.
function lpzSoftwareGL() {
  var gl = document.createElement('canvas').getContext('webgl');
  if (!gl) return true;
  var info = gl.getExtension('WEBGL_debug_renderer_info');
  var name = String(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
  var lose = gl.getExtension('WEBGL_lose_context');
  if (lose) lose.loseContext();
  return /swiftshader|llvmpipe|software/i.test(name);
}

function lpzSurface(params) {
  return LPZ_QUALITY.high ? new THREE.MeshPhongMaterial(params) : new THREE.MeshLambertMaterial(params);
}

function lpzMaterial(color) {
  var c = color || [0.7, 0.7, 0.7, 1];
  var m = lpzSurface({color: new THREE.Color(c[0], c[1], c[2]), shininess: 40});
  if (c[3] < 1) { m.transparent = true; m.opacity = c[3]; }
  return m;
}

// A checkered ground like LpzRobots' (1 m squares, the dark ones 0.82 of the colour), computed in
// the shader: on WebGL drawn by the CPU the lookups of a checkered texture took half of the
// ground's drawing time. The squares are box-filtered over the pixel's footprint, so far off they blend to grey
// as a mipmapped texture does instead of flickering. size: the plane's [width, height]. Lit per
// vertex in every quality: on a flat plane that is exactly per-pixel diffuse light (shadows still
// per pixel), and most of a view's pixels are ground.
function lpzCheckeredSurface(color, size) {
  var m = new THREE.MeshLambertMaterial({color: new THREE.Color(color[0], color[1], color[2])});
  m.extensions = {derivatives: true};
  m.onBeforeCompile = function (shader) {
    shader.uniforms.lpzGroundSize = {value: new THREE.Vector2(size[0], size[1])};
    shader.vertexShader = 'uniform vec2 lpzGroundSize;\nvarying vec2 lpzSquare;\n' +
      shader.vertexShader.replace('#include <begin_vertex>', '#include <begin_vertex>\n  lpzSquare = uv * lpzGroundSize;');
    shader.fragmentShader = 'varying vec2 lpzSquare;\n' + shader.fragmentShader.replace('#include <map_fragment>', [
      '  vec2 w = fwidth(lpzSquare) + 1e-4;',
      '  vec2 wave = 2.0 * (abs(fract((lpzSquare - 0.5 * w) * 0.5) - 0.5) - abs(fract((lpzSquare + 0.5 * w) * 0.5) - 0.5)) / w;',
      '  diffuseColor.rgb *= mix(0.82, 1.0, 0.5 + 0.5 * wave.x * wave.y);'].join('\n'));
  };
  return m;
}

// Geometries and materials are shared between shapes of the same size and colour (50 robots
// of one kind: one set of buffers, fewer state changes for the renderer).
var LPZ_GEOMETRIES = {}, LPZ_MATERIALS = {};
function lpzShared(cache, key, make) {
  if (!cache[key]) cache[key] = make();
  return cache[key];
}

// A capsule along local z in one mesh: the outline of half a capsule turned about its axis
// (rings: points on each quarter circle of the outline).
function lpzCapsuleGeometry(radius, length, segments, rings) {
  var outline = [], i, a;
  for (i = 0; i <= rings; i++) { a = -Math.PI / 2 + (Math.PI / 2) * i / rings; outline.push(new THREE.Vector2(radius * Math.cos(a), -length / 2 + radius * Math.sin(a))); }
  for (i = 0; i <= rings; i++) { a = (Math.PI / 2) * i / rings; outline.push(new THREE.Vector2(radius * Math.cos(a), length / 2 + radius * Math.sin(a))); }
  var g = new THREE.LatheBufferGeometry(outline, segments);
  g.rotateX(Math.PI / 2);  // the lathe's axis is y, ours z
  return g;
}

// A shape's geometry with `segments` facets around (round shapes; full detail when omitted).
function lpzShapeGeometry(shape, segments) {
  var s = shape.size, n = segments || (LPZ_QUALITY.high ? 24 : 14);
  return lpzShared(LPZ_GEOMETRIES, shape.shape + ':' + s.join(',') + ':' + n, function () {
    switch (shape.shape) {
      case 'box': return new THREE.BoxBufferGeometry(s[0], s[1], s[2]);
      case 'sphere': return new THREE.SphereBufferGeometry(s[0], n, Math.round(n * 2 / 3));
      case 'cylinder': {
        var cyl = new THREE.CylinderBufferGeometry(s[0], s[0], s[1], n);
        cyl.rotateX(Math.PI / 2);  // three's cylinders run along y, ours along local z
        return cyl;
      }
      case 'capsule': return lpzCapsuleGeometry(s[0], s[1], n, n >= 14 ? 8 : Math.ceil(n / 2));
      default: return null;
    }
  });
}

// Round shapes far from the camera get fewer facets: WebGL drawn by the CPU pays per triangle, and
// a crowd of robots seen at once is a few dozen pixels each. From `radii` shape radii away a level
// with `segments` facets around is drawn (the shape is then at most 22, 11 pixels in radius on a
// 720-line view; a robot followed by the camera stays in full detail).
var LPZ_DETAIL_LEVELS = [{radii: 35, segments: 8}, {radii: 70, segments: 6}];
function lpzRoundShape(shape, material) {
  var lod = new THREE.LOD();
  lod.addLevel(new THREE.Mesh(lpzShapeGeometry(shape), material), 0);
  LPZ_DETAIL_LEVELS.forEach(function (level) {
    lod.addLevel(new THREE.Mesh(lpzShapeGeometry(shape, level.segments), material), level.radii * shape.size[0]);
  });
  return lod;
}

// One mesh for a BodyShape, in its body's frame.
function lpzShapeObject(shape) {
  var s = shape.size, obj;
  var c = shape.color || [0.7, 0.7, 0.7, 1];
  if (shape.shape === 'plane') {
    var w = s[0] > 0 ? s[0] : 60, h = s[1] > 0 ? s[1] : 60;
    obj = new THREE.Mesh(new THREE.PlaneBufferGeometry(w, h), lpzCheckeredSurface(c, [w, h]));  // normal +z already
    obj.receiveShadow = true;
    obj.userData.ground = true;
  } else {
    var material = lpzShared(LPZ_MATERIALS, c.join(','), function () { return lpzMaterial(c); });
    var geometry = lpzShapeGeometry(shape);
    if (!geometry) {
      console.warn('lpz viewer: shape ' + shape.name + ' has unknown kind ' + shape.shape + '; drawn as a small box');
      obj = new THREE.Mesh(lpzShapeGeometry({shape: 'box', size: [0.05, 0.05, 0.05]}), material);
    } else obj = shape.shape === 'box' ? new THREE.Mesh(geometry, material) : lpzRoundShape(shape, material);
  }
  obj.position.fromArray(shape.position || [0, 0, 0]);
  obj.quaternion.fromArray(shape.orientation || [0, 0, 0, 1]);
  obj.name = shape.name;
  obj.traverse(function (o) { if (o.isMesh && !o.userData.ground) { o.castShadow = true; o.receiveShadow = true; } });
  return obj;
}

// The height-map terrain as one mesh: heights[row * columns + column], row 0 at -size_y/2.
function lpzTerrainMesh(g) {
  var cols = g.terrain_columns, rows = g.terrain_rows, sx = g.terrain_size[0], sy = g.terrain_size[1];
  var p = g.terrain_position, heights = g.terrain_heights;
  var pos = new Float32Array(cols * rows * 3), colors = new Float32Array(cols * rows * 3);
  var lo = Infinity, hi = -Infinity, i;
  for (i = 0; i < heights.length; i++) { lo = Math.min(lo, heights[i]); hi = Math.max(hi, heights[i]); }
  var base = new THREE.Color(g.terrain_color[0], g.terrain_color[1], g.terrain_color[2]);
  for (var r = 0; r < rows; r++) {
    for (var c = 0; c < cols; c++) {
      i = r * cols + c;
      pos[3 * i] = p[0] - sx / 2 + (cols > 1 ? c * sx / (cols - 1) : 0);
      pos[3 * i + 1] = p[1] - sy / 2 + (rows > 1 ? r * sy / (rows - 1) : 0);
      pos[3 * i + 2] = p[2] + heights[i];
      var shade = 0.7 + 0.45 * (hi > lo ? (heights[i] - lo) / (hi - lo) : 0.5);  // higher is lighter
      colors[3 * i] = base.r * shade; colors[3 * i + 1] = base.g * shade; colors[3 * i + 2] = base.b * shade;
    }
  }
  var index = [];
  for (r = 0; r + 1 < rows; r++) {
    for (c = 0; c + 1 < cols; c++) {
      var a = r * cols + c, b = a + 1, d = a + cols, e = d + 1;
      index.push(a, b, e, a, e, d);
    }
  }
  var geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  geo.setAttribute('color', new THREE.BufferAttribute(colors, 3));
  geo.setIndex(index);
  geo.computeVertexNormals();
  var mesh = new THREE.Mesh(geo, lpzSurface({vertexColors: THREE.VertexColors, shininess: 5}));
  mesh.name = 'terrain';
  mesh.receiveShadow = true;
  return mesh;
}

// An IR ray as a thin beam from its origin along its direction, in its body's frame.
var LPZ_RAY_GEOMETRY = null;
function lpzRayBeam(ray) {
  if (!LPZ_RAY_GEOMETRY) {
    LPZ_RAY_GEOMETRY = new THREE.CylinderBufferGeometry(0.008, 0.008, 1, 6);
    LPZ_RAY_GEOMETRY.translate(0, 0.5, 0);  // from 0 to 1 along y
  }
  var beam = new THREE.Mesh(LPZ_RAY_GEOMETRY, new THREE.MeshBasicMaterial({color: lpzRayColor(0)}));
  beam.name = 'ray ' + ray.channel;
  beam.position.fromArray(ray.origin);
  beam.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), new THREE.Vector3().fromArray(ray.direction).normalize());
  lpzSetRayValue(beam, ray, 0);
  return beam;
}

// value = 1 - d/range for a hit at distance d: the beam ends at the hit, full length when nothing is seen.
function lpzSetRayValue(beam, ray, value) {
  var v = Math.max(0, Math.min(1, value || 0));
  beam.scale.set(1, Math.max(0.02, v > 0.005 ? ray.range * (1 - v) : ray.range), 1);
  beam.material.color.copy(lpzRayColor(v));
}

// A text label above a robot (sprite, always facing the camera).
function lpzLabel(text) {
  var canvas = document.createElement('canvas');
  canvas.width = 256; canvas.height = 64;
  var g = canvas.getContext('2d');
  g.font = 'bold 34px sans-serif';
  g.textAlign = 'center'; g.textBaseline = 'middle';
  g.lineWidth = 6; g.strokeStyle = 'rgba(0,0,0,0.6)'; g.strokeText(text, 128, 32);
  g.fillStyle = '#ffffff'; g.fillText(text, 128, 32);
  var sprite = new THREE.Sprite(new THREE.SpriteMaterial({map: new THREE.CanvasTexture(canvas), depthTest: false}));
  sprite.scale.set(0.6, 0.15, 1);
  sprite.renderOrder = 10;
  return sprite;
}

// What one owner (a robot, or a world's movable obstacles) draws: a group per body.
class LpzBodySet {
  constructor(id, bodyCount) {
    this.id = id;
    this.bodies = [];
    this.root = new THREE.Group();
    this.root.name = id;
    for (var b = 0; b < bodyCount; b++) {
      var g = new THREE.Group();
      g.name = id + '#' + b;
      this.bodies.push(g);
      this.root.add(g);
    }
    this.shapes = [];   // {shape, object}
    this.rays = [];     // {ray, line}
    this.step = null;
  }
  // The body group a shape belongs to, or null for a static shape (world frame).
  bodyGroup(index) { return index === LPZ_STATIC_BODY || index >= this.bodies.length ? null : this.bodies[index]; }

  setPoses(poses, step) {
    // The heading the follow camera keeps behind: the way the robot moves (a rolling sphere's
    // own axes spin), kept while it stands still.
    if (this.bodies.length && poses.length >= 3) {
      var dx = poses[0] - this.bodies[0].position.x, dy = poses[1] - this.bodies[0].position.y;
      var moved = Math.sqrt(dx * dx + dy * dy);
      if (moved > 1e-3 && moved < 2 && this.step !== null) this.heading = new THREE.Vector3(dx / moved, dy / moved, 0);
    }
    for (var b = 0; b < this.bodies.length && 7 * b + 6 < poses.length; b++) {
      var o = 7 * b;
      this.bodies[b].position.set(poses[o], poses[o + 1], poses[o + 2]);
      this.bodies[b].quaternion.set(poses[o + 3], poses[o + 4], poses[o + 5], poses[o + 6]);
    }
    this.step = step;
  }
}

var LPZ_CROWD = 8;  // robots from which only the watched one is labelled

class LpzScene {
  constructor(container, quality) {
    this.container = container;
    LPZ_QUALITY.high = quality === 'high' || (quality !== 'low' && !lpzSoftwareGL());
    this.quality = LPZ_QUALITY.high ? 'high' : 'low';
    this.renderer = new THREE.WebGLRenderer({antialias: LPZ_QUALITY.high});
    this.renderer.setPixelRatio(1);
    this.renderer.shadowMap.enabled = LPZ_QUALITY.high;
    // Soft edges from 9 filtered taps spread over 2 texels: as soft as PCFSoftShadowMap's 36 lookups
    // per pixel to the eye, at a third of the cost of a video frame drawn by the CPU.
    this.renderer.shadowMap.type = THREE.PCFShadowMap;
    this.renderer.setClearColor(0xb8cce0);
    container.appendChild(this.renderer.domElement);
    this.canvas = this.renderer.domElement;

    this.scene = new THREE.Scene();
    this.scene.fog = new THREE.Fog(0xb8cce0, 30, 90);
    this.camera = new THREE.PerspectiveCamera(50, 16 / 9, 0.05, 300);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-4, -5, 3.5);
    this.controls = new THREE.OrbitControls(this.camera, this.canvas);
    this.controls.target.set(0, 0, 0.2);
    this.controls.enableDamping = true;
    this.controls.dampingFactor = 0.15;
    this.controls.update();

    this.scene.add(new THREE.HemisphereLight(0xeef4ff, 0x404030, 0.65));
    var sun = new THREE.DirectionalLight(0xffffff, 0.75);
    sun.position.set(-6, -4, 12);
    sun.castShadow = true;
    sun.shadow.mapSize.set(2048, 2048);
    sun.shadow.bias = -0.0005;
    sun.shadow.radius = 2;
    var sc = sun.shadow.camera;  // a box around what the camera looks at (it follows, see render)
    sc.left = sc.bottom = -8; sc.right = sc.top = 8; sc.near = 1; sc.far = 40;
    this.sun = sun;
    this.scene.add(sun);
    this.scene.add(sun.target);

    this.robots = {};      // robot id -> LpzBodySet
    this.worlds = {};      // "<sim>/<world>" -> {set: LpzBodySet, geometry}
    this.defaultGround = null;
    this.ensureDefaultGround();

    this.mode = 'orbit';   // 'orbit' | 'follow' | 'tv'
    this.target = null;    // robot id the follow/TV camera aims at
    this.tvPosition = new THREE.Vector3(-5, -5, 3);
    this.smoothing = 0.35; // seconds: time constant of camera moves
    this.lookAt = new THREE.Vector3(0, 0, 0.2);
  }

  // A ground for recordings or sims that announce none, so a robot never floats in the void.
  ensureDefaultGround() {
    if (this.defaultGround) return;
    this.defaultGround = lpzShapeObject({name: 'ground', shape: 'plane', size: [0, 0, 0], color: [0.62, 0.66, 0.58, 1],
                                         body: LPZ_STATIC_BODY, position: [0, 0, 0], orientation: [0, 0, 0, 1]});
    this.scene.add(this.defaultGround);
  }

  setShadows(on) {
    this.renderer.shadowMap.enabled = on;
    this.scene.traverse(function (o) { if (o.material) o.material.needsUpdate = true; });
  }

  resize(width, height) {
    this.renderer.setSize(width, height, false);
    this.canvas.style.width = width + 'px';
    this.canvas.style.height = height + 'px';
    this.camera.aspect = width / Math.max(1, height);
    this.camera.updateProjectionMatrix();
  }

  addShapes(set, shapes) {
    var self = this;
    shapes.forEach(function (shape) {
      var obj = lpzShapeObject(shape);
      var group = set.bodyGroup(shape.body);
      (group || set.root).add(obj);
      set.shapes.push({shape: shape, object: obj});
      if (shape.shape === 'plane' && self.defaultGround) {
        self.scene.remove(self.defaultGround);
        self.defaultGround = null;
      }
    });
  }

  setRobot(description, geometry) {
    var id = description.robot_id;
    var old = this.robots[id];
    if (old && !geometry) { old.description = description; return; }  // geometry may follow later
    if (old) this.scene.remove(old.root);
    var set = new LpzBodySet(id, geometry ? geometry.body_count : 1);
    set.description = description;
    set.geometry = geometry || null;
    set.worldKey = description.sim_id + '/' + description.world;
    if (!geometry) {
      // No geometry announced (an older recording or sim): a marker at the main body's pose.
      this.addShapes(set, [{name: 'placeholder', shape: 'box', size: [0.3, 0.3, 0.3], color: [0.6, 0.6, 0.65, 1],
                            body: 0, position: [0, 0, 0], orientation: [0, 0, 0, 1]}]);
      set.label = lpzLabel(id);
      this.scene.add(set.label);
    } else {
      this.addShapes(set, geometry.shapes);
      var self = this;
      geometry.rays.forEach(function (ray) {
        var beam = lpzRayBeam(ray);
        (set.bodyGroup(ray.body) || set.root).add(beam);
        set.rays.push({ray: ray, line: beam, value: 0});
      });
      if (set.bodies.length > 0) {
        set.label = lpzLabel(id);
        self.scene.add(set.label);
      }
    }
    if (old && old.label) this.scene.remove(old.label);
    this.robots[id] = set;
    this.scene.add(set.root);
    if (!this.target && set.bodies.length > 0) this.target = id;
  }

  setWorld(geometry) {
    var key = geometry.sim_id + '/' + geometry.world;
    var old = this.worlds[key];
    if (old) this.scene.remove(old.set.root);
    var set = new LpzBodySet(geometry.world, geometry.body_count);
    this.addShapes(set, geometry.shapes);
    if (geometry.terrain_columns > 0) set.root.add(lpzTerrainMesh(geometry));
    this.worlds[key] = {set: set, geometry: geometry};
    this.scene.add(set.root);
  }

  // frame.bodies: owner id (robot or world) -> 7 values per body; frame.sensors: robot -> values.
  applyFrame(frame) {
    var bodies = frame.bodies || {}, sensors = frame.sensors || {};
    for (var owner in bodies) {
      var set = this.robots[owner] || this.worldSet(owner);
      if (set) set.setPoses(bodies[owner], frame.step);
    }
    for (var robot in sensors) {
      var r = this.robots[robot];
      if (!r) continue;
      var values = sensors[robot];
      r.rays.forEach(function (entry) {
        var v = values[entry.ray.channel];
        if (v === undefined) return;
        entry.value = v;
        lpzSetRayValue(entry.line, entry.ray, v);
      });
    }
  }

  worldSet(name) {
    for (var key in this.worlds) if (this.worlds[key].set.id === name) return this.worlds[key].set;
    return null;
  }

  robotIds() { return Object.keys(this.robots).filter(function (id) { return this.robots[id].bodies.length > 0; }, this).sort(); }

  // Where a robot is (its first body) and which way it heads (the way it moves; before it
  // has moved, its body x axis flattened).
  robotPlacement(id) {
    var set = this.robots[id];
    if (!set || set.bodies.length === 0) return null;
    var body = set.bodies[0];
    if (set.heading) return {position: body.position.clone(), forward: set.heading.clone()};
    var forward = new THREE.Vector3(1, 0, 0).applyQuaternion(body.quaternion);
    forward.z = 0;
    if (forward.lengthSq() < 1e-6) forward.set(1, 0, 0);
    forward.normalize();
    return {position: body.position.clone(), forward: forward};
  }

  setCameraMode(mode, robot) {
    if (robot) this.target = robot;
    if (!this.target) this.target = this.robotIds()[0] || null;
    if (mode === 'tv' && this.mode !== 'tv') this.tvPosition.copy(this.camera.position);
    this.mode = mode;
    this.controls.enabled = mode === 'orbit';
    if (mode === 'orbit') { this.controls.target.copy(this.lookAt); this.controls.update(); }
  }

  nextTarget(delta) {
    var ids = this.robotIds();
    if (ids.length === 0) return;
    var i = ids.indexOf(this.target);
    this.target = ids[(i + (delta || 1) + ids.length) % ids.length];
  }

  // Moves the camera toward where its mode wants it; dt in seconds (Infinity: jump there).
  updateCamera(dt) {
    var a = dt === Infinity ? 1 : 1 - Math.exp(-Math.max(0, dt) / this.smoothing);
    var place = this.target ? this.robotPlacement(this.target) : null;
    if (this.mode === 'orbit' || !place) {
      this.controls.update();
      this.lookAt.copy(this.controls.target);
      return;
    }
    var aim = place.position.clone();
    if (this.mode === 'follow') {
      var want = aim.clone().addScaledVector(place.forward, -3.2);
      want.z += 1.8;
      this.camera.position.lerp(want, a);
    } else {  // tv: stays where it is, turns to the robot
      this.camera.position.lerp(this.tvPosition, a);
    }
    this.lookAt.lerp(aim, a);
    this.camera.lookAt(this.lookAt);
  }

  render(dt) {
    this.updateCamera(dt);
    this.showWorldOf(this.target);
    var self = this, ids = Object.keys(this.robots), crowd = ids.length >= LPZ_CROWD;
    ids.forEach(function (id) {
      var set = self.robots[id];
      if (set.label && set.bodies.length) {
        set.label.position.copy(set.bodies[0].position);
        set.label.position.z += 0.55;
        set.label.visible = set.root.visible && (!crowd || id === self.target);  // a crowd: only the watched one's name
      }
    });
    // The sun's shadow box follows the robot being watched.
    this.sun.target.position.copy(this.lookAt);
    this.sun.position.copy(this.lookAt).add(new THREE.Vector3(-6, -4, 12));
    this.renderer.render(this.scene, this.camera);
  }

  // A sim's worlds are independent and share coordinates: only the watched robot's world is
  // drawn (with its robots) when there are several.
  showWorldOf(robot) {
    var set = robot && this.robots[robot];
    var key = set && this.worlds[set.worldKey] ? set.worldKey : null;
    for (var w in this.worlds) this.worlds[w].set.root.visible = !key || w === key;
    for (var id in this.robots) {
      var r = this.robots[id];
      r.root.visible = !key || r.worldKey === key || !this.worlds[r.worldKey];
    }
  }

  // What is drawn, in world coordinates, for tests and for checking a render.
  snapshot() {
    this.scene.updateMatrixWorld(true);
    var out = {robots: {}, worlds: {}};
    var v = new THREE.Vector3(), q = new THREE.Quaternion();
    function describe(set) {
      return {
        step: set.step,
        visible: set.root.visible,
        bodies: set.bodies.map(function (b) {
          b.getWorldPosition(v); b.getWorldQuaternion(q);
          return {position: v.toArray(), quaternion: q.toArray()};
        }),
        shapes: set.shapes.map(function (s) {
          s.object.getWorldPosition(v);
          return {name: s.shape.name, shape: s.shape.shape, body: s.shape.body, position: v.toArray()};
        }),
        rays: set.rays.map(function (r) { return {channel: r.ray.channel, value: r.value, color: '#' + r.line.material.color.getHexString()}; })
      };
    }
    for (var id in this.robots) out.robots[id] = describe(this.robots[id]);
    for (var key in this.worlds) {
      var w = describe(this.worlds[key].set);
      w.terrain = this.worlds[key].geometry.terrain_columns > 0;
      out.worlds[key] = w;
    }
    out.camera = {mode: this.mode, target: this.target, position: this.camera.position.toArray(), look_at: this.lookAt.toArray()};
    return out;
  }
}
