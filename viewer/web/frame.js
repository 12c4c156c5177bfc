// SPDX-License-Identifier: MIT
// The viewer's binary frame message (layout in docs/viewer.md, section Frames) read into
// the shape the page draws from: {type: 'frame', step, sim_time, bodies: {owner: Float32Array
// of 7 per body}, sensors: {robot: Float32Array}}. The arrays are views of the message, not copies.
// `owners` is the table of the viewer's newest "owners" message; an entry whose owner the
// table does not hold yet is left out (the table always comes before the frames that use it).
'use strict';

function lpzDecodeFrame(buffer, owners) {
  var view = new DataView(buffer);
  if (buffer.byteLength < 28 || view.getUint32(0, false) !== 0x4C505A46) throw new Error('not a frame message (no LPZF)');
  var frame = {
    type: 'frame',
    step: Number(view.getBigUint64(8, true)),
    sim_time: view.getFloat64(16, true),
    bodies: {},
    sensors: {},
  };
  var entries = view.getUint32(24, true), at = 28;
  for (var i = 0; i < entries; i++) {
    if (at + 12 > buffer.byteLength) throw new Error('frame message ends inside entry ' + i);
    var owner = owners[view.getUint32(at, true)];
    var poses = view.getUint32(at + 4, true), sensors = view.getUint32(at + 8, true);
    at += 12;
    if (at + 4 * (poses + sensors) > buffer.byteLength) throw new Error('frame message ends inside entry ' + i);
    if (owner !== undefined) {
      if (poses > 0) frame.bodies[owner] = new Float32Array(buffer, at, poses);
      if (sensors > 0) frame.sensors[owner] = new Float32Array(buffer, at + 4 * poses, sensors);
    }
    at += 4 * (poses + sensors);
  }
  if (at !== buffer.byteLength) throw new Error('frame message has ' + (buffer.byteLength - at) + ' bytes after its entries');
  return frame;
}
