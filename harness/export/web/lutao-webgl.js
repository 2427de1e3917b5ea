// lutao-webgl.js -- lutao's AO in WebGL 1 (GLSL ES 1.00) or WebGL 2 (GLSL ES 3.00). No dependencies.
//
// The effect, from your depth texture to your frame (lutao-effect.js plans the passes):
//
//   const ao = await createLutaoAO(gl, { width, height, radius: 0.5 });
//   ao.render(depthTexture, { near, far, fovY }, { color: colorTexture });   // to the canvas
//   ao.setParameters({ intensity: 1.5 }); ao.resize(w, h); ao.dispose();
//
// render() saves every piece of GL state it touches (program, framebuffer, viewport, VAO, buffers,
// texture units, samplers, blend/depth/stencil/cull/scissor, colour mask, pixel store) and restores it.
//
// One program alone: `program` is its entry of the manifest's `programs` section (the contract:
// glsl_es/manifest.json, or contract.json in an exported bundle); `sources` its two stages.
//
//   const pass = createPass(gl, program, {vertex, fragment});
//   pass.upload('_SampleTex', {width, height, data});      // or pass.bind('_SampleTex', yourTexture)
//   pass.setUniforms(uniformsFromCamera({near, far, fovY, radius, width, height}, program));
//   pass.draw({framebuffer: null, width, height});         // AO in R, 1 = unoccluded
//
// Every texture is data, not colour: uploads never flip, premultiply or colour-convert, and the
// sampler state is the contract's (NEAREST, no mipmaps): the LUT's alpha sign code survives nothing else.

import { loadBundle, matrixColumns, packUniformBlock } from './lutao-bundle.js';
import * as effect from './lutao-effect.js';

export { uniformsFromCamera } from './lutao-uniforms.js';
export { OUTPUT } from './lutao-effect.js';

const isWebGL2 = (gl) => typeof WebGL2RenderingContext !== 'undefined' && gl instanceof WebGL2RenderingContext;

function compile(gl, type, source, file) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
    throw new Error(`lutao: ${file} does not compile here: ${gl.getShaderInfoLog(s)}`);
  }
  return s;
}

// WebGL 1 compiles an `#extension` directive only once gl.getExtension has enabled it: every
// extension a stage needs (its contract's `extensions`, else the source's own directives) is
// enabled before compiling, by its WebGL name; one the context lacks is refused by name.
const WEBGL_NAMES = { GL_EXT_draw_buffers: 'WEBGL_draw_buffers' };
export function enableExtensions(gl, program, sources) {
  if (isWebGL2(gl)) return [];
  const names = new Set();
  for (const stage of ['vertex', 'fragment']) {
    const listed = program.stages[stage]?.extensions;
    for (const e of listed ?? []) names.add(typeof e === 'string' ? e : e.name);
    for (const m of (sources[stage] ?? '').matchAll(/^[ \t]*#[ \t]*extension[ \t]+(\w+)[ \t]*:[ \t]*(\w+)/gm)) {
      if (m[1] !== 'all' && m[2] !== 'disable') names.add(m[1]);
    }
  }
  const enabled = [];
  for (const glsl of names) {
    const name = WEBGL_NAMES[glsl] ?? glsl.replace(/^GL_/, '');
    if (!gl.getExtension(name)) {
      throw new Error(`lutao: ${program.stages.fragment.file} needs ${name} (${glsl}), which this WebGL 1 context lacks`);
    }
    enabled.push(name);
  }
  return enabled;
}

function link(gl, program, sources) {
  enableExtensions(gl, program, sources);
  const p = gl.createProgram();
  gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, sources.vertex, program.stages.vertex.file));
  gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, sources.fragment, program.stages.fragment.file));
  // ES 1.00 has no layout qualifiers: the contract's location is bound before linking.
  gl.bindAttribLocation(p, program.draw.attribute.location, program.draw.attribute.name);
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) {
    throw new Error(`lutao: ${program.stages.fragment.file} does not link: ${gl.getProgramInfoLog(p)}`);
  }
  return p;
}

// texImage2D arguments of a storage format, from the contract's `storage.webgl1` / `storage.webgl2`.
function storage(gl, slot, format) {
  const gl2 = isWebGL2(gl);
  const s = slot.storage.format === format ? slot.storage[gl2 ? 'webgl2' : 'webgl1'] : FORMATS[format]?.[gl2 ? 'webgl2' : 'webgl1'];
  if (!s) throw new Error(`lutao: ${slot.hlsl_name}: no ${gl2 ? 'WebGL 2' : 'WebGL 1'} storage for ${format}`);
  if (s.extension && !gl.getExtension(s.extension)) {
    throw new Error(`lutao: ${slot.hlsl_name} as ${format} needs ${s.extension}, which this context lacks`);
  }
  const ext = s.extension ? gl.getExtension(s.extension) : null;
  const type = s.type === 'HALF_FLOAT_OES' ? ext.HALF_FLOAT_OES : gl[s.type];
  return { internal: gl2 ? gl[s.internal_format] : gl[s.format], format: gl[s.format], type };
}

// Formats a caller may upload besides the slot's own (the harness's float AO, say).
const FORMATS = {
  rgba8: { webgl1: { format: 'RGBA', type: 'UNSIGNED_BYTE' }, webgl2: { internal_format: 'RGBA8', format: 'RGBA', type: 'UNSIGNED_BYTE' } },
  rgb8: { webgl1: { format: 'RGB', type: 'UNSIGNED_BYTE' }, webgl2: { internal_format: 'RGB8', format: 'RGB', type: 'UNSIGNED_BYTE' } },
  rgba16f: { webgl1: { format: 'RGBA', type: 'HALF_FLOAT_OES', extension: 'OES_texture_half_float' }, webgl2: { internal_format: 'RGBA16F', format: 'RGBA', type: 'HALF_FLOAT' } },
  rgba32f: { webgl1: { format: 'RGBA', type: 'FLOAT', extension: 'OES_texture_float' }, webgl2: { internal_format: 'RGBA32F', format: 'RGBA', type: 'FLOAT' } },
};

function samplerParams(gl, target, sampler, setter) {
  const f = sampler.filter === 'linear' ? gl.LINEAR : gl.NEAREST;
  const w = sampler.wrap === 'repeat' ? gl.REPEAT : gl.CLAMP_TO_EDGE;
  setter(target, gl.TEXTURE_MIN_FILTER, f);
  setter(target, gl.TEXTURE_MAG_FILTER, f);
  setter(target, gl.TEXTURE_WRAP_S, w);
  setter(target, gl.TEXTURE_WRAP_T, w);
}

const isPow2 = (n) => (n & (n - 1)) === 0;

// Every piece of GL state a lutao draw touches, read so that it can be put back exactly: a pass in
// an engine's frame must leave the engine's VAO, program, bindings and viewport as they were.
export function saveState(gl, units) {
  const gl2 = isWebGL2(gl);
  const vaoExt = gl2 ? null : gl.getExtension('OES_vertex_array_object');
  const s = {
    program: gl.getParameter(gl.CURRENT_PROGRAM),
    framebuffer: gl.getParameter(gl.FRAMEBUFFER_BINDING),
    readFramebuffer: gl2 ? gl.getParameter(gl.READ_FRAMEBUFFER_BINDING) : null,
    viewport: gl.getParameter(gl.VIEWPORT),
    arrayBuffer: gl.getParameter(gl.ARRAY_BUFFER_BINDING),
    uniformBuffer: gl2 ? gl.getParameter(gl.UNIFORM_BUFFER_BINDING) : null,
    vao: gl2 ? gl.getParameter(gl.VERTEX_ARRAY_BINDING) : (vaoExt ? gl.getParameter(vaoExt.VERTEX_ARRAY_BINDING_OES) : null),
    activeTexture: gl.getParameter(gl.ACTIVE_TEXTURE),
    caps: Object.fromEntries(['BLEND', 'DEPTH_TEST', 'STENCIL_TEST', 'CULL_FACE', 'SCISSOR_TEST', 'DITHER',
                              'POLYGON_OFFSET_FILL', 'SAMPLE_ALPHA_TO_COVERAGE'].map((c) => [c, gl.isEnabled(gl[c])])),
    colorMask: gl.getParameter(gl.COLOR_WRITEMASK),
    depthMask: gl.getParameter(gl.DEPTH_WRITEMASK),
    unpack: Object.fromEntries(['UNPACK_ALIGNMENT', 'UNPACK_FLIP_Y_WEBGL', 'UNPACK_PREMULTIPLY_ALPHA_WEBGL',
                                'UNPACK_COLORSPACE_CONVERSION_WEBGL', 'PACK_ALIGNMENT'].map((p) => [p, gl.getParameter(gl[p])])),
    units: [],
  };
  if (!gl2 && !vaoExt) {
    // No VAOs: attribute 0's own state is the engine's.
    s.attrib0 = { enabled: gl.getVertexAttrib(0, gl.VERTEX_ATTRIB_ARRAY_ENABLED),
                  buffer: gl.getVertexAttrib(0, gl.VERTEX_ATTRIB_ARRAY_BUFFER_BINDING),
                  size: gl.getVertexAttrib(0, gl.VERTEX_ATTRIB_ARRAY_SIZE), type: gl.getVertexAttrib(0, gl.VERTEX_ATTRIB_ARRAY_TYPE),
                  normalized: gl.getVertexAttrib(0, gl.VERTEX_ATTRIB_ARRAY_NORMALIZED),
                  stride: gl.getVertexAttrib(0, gl.VERTEX_ATTRIB_ARRAY_STRIDE), offset: gl.getVertexAttribOffset(0, gl.VERTEX_ATTRIB_ARRAY_POINTER) };
  }
  for (const u of units) {
    gl.activeTexture(gl.TEXTURE0 + u);
    s.units.push({ unit: u, texture: gl.getParameter(gl.TEXTURE_BINDING_2D), sampler: gl2 ? gl.getParameter(gl.SAMPLER_BINDING) : null });
  }
  gl.activeTexture(s.activeTexture);
  return s;
}

export function restoreState(gl, s) {
  const gl2 = isWebGL2(gl);
  const vaoExt = gl2 ? null : gl.getExtension('OES_vertex_array_object');
  for (const u of s.units) {
    gl.activeTexture(gl.TEXTURE0 + u.unit);
    gl.bindTexture(gl.TEXTURE_2D, u.texture);
    if (gl2) gl.bindSampler(u.unit, u.sampler);
  }
  gl.activeTexture(s.activeTexture);
  if (gl2) gl.bindVertexArray(s.vao);
  else if (vaoExt) vaoExt.bindVertexArrayOES(s.vao);
  if (s.attrib0) {
    const a = s.attrib0;
    if (a.buffer) {
      gl.bindBuffer(gl.ARRAY_BUFFER, a.buffer);
      gl.vertexAttribPointer(0, a.size, a.type, a.normalized, a.stride, a.offset);
    }
    if (a.enabled) gl.enableVertexAttribArray(0); else gl.disableVertexAttribArray(0);
  }
  gl.bindBuffer(gl.ARRAY_BUFFER, s.arrayBuffer);
  if (gl2) gl.bindBuffer(gl.UNIFORM_BUFFER, s.uniformBuffer);
  gl.useProgram(s.program);
  gl.bindFramebuffer(gl.FRAMEBUFFER, s.framebuffer);
  if (gl2) gl.bindFramebuffer(gl.READ_FRAMEBUFFER, s.readFramebuffer);
  gl.viewport(s.viewport[0], s.viewport[1], s.viewport[2], s.viewport[3]);
  for (const [c, on] of Object.entries(s.caps)) (on ? gl.enable : gl.disable).call(gl, gl[c]);
  gl.colorMask(...s.colorMask);
  gl.depthMask(s.depthMask);
  for (const [p, v] of Object.entries(s.unpack)) gl.pixelStorei(gl[p], v);
}

// Integer uniforms (a user's `int` constant) are set as integers: uniform1f on an int is an error.
const isInt = (type) => /^(int|uint|ivec|uvec)/.test(type ?? '');

export function createPass(gl, program, sources) {
  if (program.language === 'es300' && !isWebGL2(gl)) {
    throw new Error(`lutao: ${program.stages.fragment.file} is GLSL ES 3.00 and needs a WebGL 2 context`);
  }
  const before = saveState(gl, []);
  const prog = link(gl, program, sources);
  // A vertex array of its own (WebGL 2, or WebGL 1's OES_vertex_array_object): the engine's bound
  // VAO and its attribute 0 are never touched.
  const vaoExt = isWebGL2(gl) ? null : gl.getExtension('OES_vertex_array_object');
  const vao = isWebGL2(gl) ? gl.createVertexArray() : (vaoExt ? vaoExt.createVertexArrayOES() : null);
  const bindVao = (v) => (isWebGL2(gl) ? gl.bindVertexArray(v) : vaoExt?.bindVertexArrayOES(v));
  const vbo = gl.createBuffer();
  const loc = program.draw.attribute.location;
  if (vao) bindVao(vao);
  gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
  gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(program.draw.vertices), gl.STATIC_DRAW);
  if (vao) {
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 8, 0);
  }
  const slots = Object.fromEntries(program.textures.map((t) => [t.hlsl_name, t]));
  const bound = {};      // hlsl_name -> {texture, owned, sampler}
  const values = {};
  let ubo = null;
  if (program.uniforms.set_by === 'block') {
    const index = gl.getUniformBlockIndex(prog, program.uniforms.block);
    gl.uniformBlockBinding(prog, index, 0);
    ubo = gl.createBuffer();
  }
  restoreState(gl, before);
  const units = program.textures.map((t) => t.unit);

  function slotOf(name) {
    const s = slots[name];
    if (!s) throw new Error(`lutao: ${program.stages.fragment.file} has no texture ${name}; it reads ${Object.keys(slots).join(', ')}`);
    return s;
  }

  return {
    program: prog,
    contract: program,
    // Upload pixel data into a texture of the slot's storage format; row 0 = bottom of the image.
    upload(name, image, format = null, sampler = null) {
      const slot = slotOf(name);
      const fmt = format || slot.storage.format;
      const st = storage(gl, slot, fmt);
      const smp = { ...slot.sampler, ...(sampler || {}) };
      if (!isWebGL2(gl) && smp.wrap === 'repeat' && !(isPow2(image.width) && isPow2(image.height))) {
        throw new Error(`lutao: ${name} is ${image.width}x${image.height}: WebGL 1 cannot repeat a non-power-of-two texture`);
      }
      // LINEAR on a float texture needs its own extension enabled (WebGL 1 half and full float,
      // WebGL 2 full float); without it the texture is incomplete and samples as black.
      const linearExt = smp.filter === 'linear' &&
        ({ rgba16f: isWebGL2(gl) ? null : 'OES_texture_half_float_linear', rgba32f: 'OES_texture_float_linear' })[fmt];
      if (linearExt && !gl.getExtension(linearExt)) {
        throw new Error(`lutao: ${name} as ${fmt} with LINEAR filtering needs ${linearExt}, which this context lacks`);
      }
      const saved = saveState(gl, [0]);
      const tex = gl.createTexture();
      gl.activeTexture(gl.TEXTURE0);
      gl.bindTexture(gl.TEXTURE_2D, tex);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
      gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
      gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
      gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
      gl.texImage2D(gl.TEXTURE_2D, 0, st.internal, image.width, image.height, 0, st.format, st.type, image.data);
      samplerParams(gl, gl.TEXTURE_2D, smp, (t, p, v) => gl.texParameteri(t, p, v));
      restoreState(gl, saved);
      if (bound[name]?.owned) gl.deleteTexture(bound[name].texture);
      bound[name] = { texture: tex, owned: true, sampler: smp };
      return tex;
    },
    // Use a texture the engine owns (its G-buffer, the previous pass's target). WebGL 2 samples it
    // through a sampler object with the contract's state; WebGL 1 sets that state on the texture.
    bind(name, texture, sampler = null) {
      const slot = slotOf(name);
      const smp = { ...slot.sampler, ...(sampler || {}) };
      const old = bound[name];
      if (old?.owned) gl.deleteTexture(old.texture);
      let so = old?.samplerObject && JSON.stringify(old.sampler) === JSON.stringify(smp) ? old.samplerObject : null;
      if (isWebGL2(gl)) {
        if (!so) {
          if (old?.samplerObject) gl.deleteSampler(old.samplerObject);
          so = gl.createSampler();
          samplerParams(gl, null, smp, (_, p, v) => gl.samplerParameteri(so, p, v));
        }
      } else {
        const saved = saveState(gl, [0]);
        gl.activeTexture(gl.TEXTURE0);
        gl.bindTexture(gl.TEXTURE_2D, texture);
        samplerParams(gl, gl.TEXTURE_2D, smp, (t, p, v) => gl.texParameteri(t, p, v));
        restoreState(gl, saved);
      }
      bound[name] = { texture, owned: false, sampler: smp, samplerObject: so };
    },
    setUniforms(v) {
      Object.assign(values, v);
    },
    // One draw into `framebuffer` (null: the canvas); every piece of state it touches is put back.
    draw({ framebuffer = null, width, height }) {
      const saved = saveState(gl, units);
      try {
        drawNow(framebuffer, width, height);
      } finally {
        restoreState(gl, saved);
      }
    },
    dispose() {
      for (const b of Object.values(bound)) {
        if (b.owned) gl.deleteTexture(b.texture);
        if (b.samplerObject) gl.deleteSampler(b.samplerObject);
      }
      gl.deleteBuffer(vbo);
      if (vao) (isWebGL2(gl) ? gl.deleteVertexArray(vao) : vaoExt.deleteVertexArrayOES(vao));
      if (ubo) gl.deleteBuffer(ubo);
      gl.deleteProgram(prog);
    },
  };

  function drawNow(framebuffer, width, height) {
    gl.useProgram(prog);
    gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
    gl.viewport(0, 0, width, height);
    for (const c of ['BLEND', 'DEPTH_TEST', 'STENCIL_TEST', 'CULL_FACE', 'SCISSOR_TEST', 'POLYGON_OFFSET_FILL',
                     'SAMPLE_ALPHA_TO_COVERAGE']) gl.disable(gl[c]);
    gl.colorMask(true, true, true, true);
    for (const t of program.textures) {
      const b = bound[t.hlsl_name];
      if (!b) throw new Error(`lutao: no texture given for ${t.hlsl_name} (${t.image})`);
      gl.activeTexture(gl.TEXTURE0 + t.unit);
      gl.bindTexture(gl.TEXTURE_2D, b.texture);
      if (isWebGL2(gl)) gl.bindSampler(t.unit, b.samplerObject || null);
      const loc = gl.getUniformLocation(prog, t.name);
      if (loc !== null) gl.uniform1i(loc, t.unit);
    }
    const u = program.uniforms;
    if (u.set_by === 'block') {
      const buf = packUniformBlock(u.members, values, u.size);
      gl.bindBuffer(gl.UNIFORM_BUFFER, ubo);
      gl.bufferData(gl.UNIFORM_BUFFER, buf, gl.DYNAMIC_DRAW);
      gl.bindBufferBase(gl.UNIFORM_BUFFER, 0, ubo);
    } else {
      for (const m of u.members) {
        const loc = gl.getUniformLocation(prog, m.name);
        const v = values[m.member] ?? m.default;
        if (loc === null || v === undefined) continue;
        const a = [].concat(v);
        const mat = /^mat([234])(?:x([234]))?$/.exec(m.type ?? '');
        if (mat) {
          const fn = `uniformMatrix${mat[1]}${mat[2] && mat[2] !== mat[1] ? 'x' + mat[2] : ''}fv`;
          gl[fn](loc, false, matrixColumns(m.type, m.matrix_order, a).flat());
          continue;
        }
        // By the type's component count, not the values': an array (`count`) takes all its elements
        // in one *v call (a float4[3] is 12 numbers to uniform4fv).
        const n = Number((/vec([234])/.exec(m.type ?? '') ?? [0, 1])[1]);
        if (/^(uint|uvec)/.test(m.type ?? '')) {
          ({ 1: () => gl.uniform1uiv(loc, a), 2: () => gl.uniform2uiv(loc, a), 3: () => gl.uniform3uiv(loc, a),
             4: () => gl.uniform4uiv(loc, a) })[n]();
        } else if (isInt(m.type)) {
          ({ 1: () => gl.uniform1iv(loc, a), 2: () => gl.uniform2iv(loc, a), 3: () => gl.uniform3iv(loc, a),
             4: () => gl.uniform4iv(loc, a) })[n]();
        } else {
          ({ 1: () => gl.uniform1fv(loc, a), 2: () => gl.uniform2fv(loc, a), 3: () => gl.uniform3fv(loc, a),
             4: () => gl.uniform4fv(loc, a) })[n]();
        }
      }
    }
    if (vao) {
      bindVao(vao);
    } else {
      gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 8, 0);
    }
    gl.drawArrays(gl.TRIANGLES, 0, program.draw.vertex_count);
  }
}

// ---- the AO effect -----------------------------------------------------------------------------

// The best storage for an AO image this context can render to: float (exact), else half, else 8 bits.
function aoFormat(gl) {
  if (isWebGL2(gl)) {
    if (gl.getExtension('EXT_color_buffer_float')) return { internal: gl.RGBA32F, format: gl.RGBA, type: gl.FLOAT, read: 'float' };
    if (gl.getExtension('EXT_color_buffer_half_float')) return { internal: gl.RGBA16F, format: gl.RGBA, type: gl.HALF_FLOAT, read: 'float' };
  } else if (gl.getExtension('OES_texture_float') && gl.getExtension('WEBGL_color_buffer_float')) {
    return { internal: gl.RGBA, format: gl.RGBA, type: gl.FLOAT, read: 'float' };
  }
  return { internal: isWebGL2(gl) ? gl.RGBA8 : gl.RGBA, format: gl.RGBA, type: gl.UNSIGNED_BYTE, read: 'byte' };
}

function makeTarget(gl, width, height, fmt) {
  const saved = saveState(gl, [0]);
  const texture = gl.createTexture();
  gl.activeTexture(gl.TEXTURE0);
  gl.bindTexture(gl.TEXTURE_2D, texture);
  gl.texImage2D(gl.TEXTURE_2D, 0, fmt.internal, width, height, 0, fmt.format, fmt.type, null);
  for (const [p, v] of [[gl.TEXTURE_MIN_FILTER, gl.NEAREST], [gl.TEXTURE_MAG_FILTER, gl.NEAREST],
                        [gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE], [gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE]]) gl.texParameteri(gl.TEXTURE_2D, p, v);
  const framebuffer = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0);
  const ok = gl.checkFramebufferStatus(gl.FRAMEBUFFER) === gl.FRAMEBUFFER_COMPLETE;
  restoreState(gl, saved);
  if (!ok) throw new Error(`lutao: a ${width}x${height} render target of this format is not renderable here`);
  return { texture, framebuffer, width, height, fmt };
}

function freeTarget(gl, t) {
  gl.deleteFramebuffer(t.framebuffer);
  gl.deleteTexture(t.texture);
}

// The bits of a depth texture: WebGL cannot ask a texture for its format, but a framebuffer with it
// attached answers (WebGL 2: the attachment's DEPTH_SIZE; WebGL 1: DEPTH_BITS of the bound one).
// Null for a colour texture (window depth in R of a float target): a depth attachment of colour is
// incomplete, and only a complete framebuffer is asked (no GL error raised, none of the app's eaten).
function depthBitsOf(gl, texture) {
  const saved = saveState(gl, []);
  const fb = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.TEXTURE_2D, texture, 0);
  let bits = null;
  if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) === gl.FRAMEBUFFER_COMPLETE) {
    bits = isWebGL2(gl)
      ? gl.getFramebufferAttachmentParameter(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE)
      : gl.getParameter(gl.DEPTH_BITS);
  }
  restoreState(gl, saved);
  gl.deleteFramebuffer(fb);
  return bits || null;
}

// A 16-bit depth texture (DEPTH_COMPONENT16; WebGL 1's UNSIGNED_SHORT depth) is refused the first time
// it is given, with what it costs (lutao-effect.js refuseDepth16).
function checkDepthBits(gl, depth, cam, cache) {
  if (!cache.has(depth)) cache.set(depth, depthBitsOf(gl, depth));
  const bits = cache.get(depth);
  if (bits !== null && bits <= 16) {
    effect.refuseDepth16(`a ${bits}-bit depth texture (DEPTH_COMPONENT16)`, cam,
                         'DEPTH_COMPONENT24 or DEPTH_COMPONENT32F (WebGL 1: WEBGL_depth_texture with UNSIGNED_INT)');
  }
}

// The AO effect in one object. `options`: width, height (the frame), the parameters of
// lutao-effect.js (radius, intensity, bias, blur, scale, output, split), `bundle` (a loadBundle()
// result; default: the bundle this module is in) and `program` (shader[.variant]; default: the
// bundle's own).
export async function createLutaoAO(gl, options = {}) {
  const { width, height, bundle = null, program = null, ...given } = options;
  if (!(width >= 1 && height >= 1)) throw new Error(`lutao: createLutaoAO needs width and height >= 1, got ${width}x${height}`);
  // The depth buffer's conventions (reversedZ, logarithmic, orthographic): refused here if lutao
  // cannot handle them, before anything is loaded or compiled.
  const apiName = isWebGL2(gl) ? 'webgl2' : 'webgl1';
  const { conventions, rest } = effect.conventions(given, { api: apiName });
  let used = { ...conventions };       // what the last frame rendered with
  const b = bundle ?? await loadBundle(new URL('./', import.meta.url));
  const target = isWebGL2(gl) ? 'es300' : 'es100';
  const params = { ...effect.defaults(b.contract), ...effect.checkParameters(rest, b.contract) };
  const progs = effect.programs({ ...b.contract, ssao: program ?? b.contract.ssao });
  effect.checkProgram(conventions, b.program(progs.ssao, target).contract);
  const passes = {};
  const passFor = (name) => {
    if (!passes[name]) {
      const p = b.program(name, target);
      passes[name] = createPass(gl, p.contract, p.sources);
      if (p.contract.textures.some((t) => t.hlsl_name === '_SampleTex')) passes[name].upload('_SampleTex', b.lut);
      if (p.contract.textures.some((t) => t.hlsl_name === '_NoiseTex')) passes[name].upload('_NoiseTex', b.noise);
    }
    return passes[name];
  };
  const fmt = aoFormat(gl);
  const depthBits = new WeakMap();      // each depth texture's bits, read once
  // The G-buffer in float where the context renders float (the same encoding, decoded to float32
  // precision: no 16-bit depth bands at far/near = 10^5); else RGBA8, whose depth steps are far/65536.
  const gbufferFmt = fmt.type === gl.FLOAT ? fmt
    : { internal: isWebGL2(gl) ? gl.RGBA8 : gl.RGBA, format: gl.RGBA, type: gl.UNSIGNED_BYTE, read: 'byte' };
  let size = { width, height };
  let targets = {};
  const targetFor = (name, w, h) => {
    const t = targets[name];
    if (t && t.width === w && t.height === h) return t;
    if (t) freeTarget(gl, t);
    targets[name] = makeTarget(gl, w, h, name === 'gbuffer' ? gbufferFmt : fmt);
    return targets[name];
  };
  const passName = (step, hasNormals) => (step.pass === 'encode' ? (hasNormals ? progs.encodeNormals : progs.encode) : progs[step.pass]);
  // Every program compiles now, not in the first frame.
  for (const n of [progs.encode, progs.ssao, progs.upsample, progs.blur, progs.composite]) passFor(n);

  const api = {
    get parameters() { return { ...params }; },
    get size() { return { ...size }; },
    // The depth conventions this effect was made for, and the G-buffer's storage ('float' or 'byte').
    get conventions() { return { ...used }; },
    get gbufferFormat() { return gbufferFmt.read; },
    contract: b.contract,
    // Change any parameter; the camera and everything else stay as they are.
    setParameters(values) {
      Object.assign(params, effect.checkParameters(values, b.contract));
    },
    resize(w, h) {
      if (!(w >= 1 && h >= 1)) throw new Error(`lutao: resize needs width and height >= 1, got ${w}x${h}`);
      size = { width: w, height: h };
    },
    // `depth`: your WebGLTexture of window depth (a depth texture, or depth in R of a float target),
    // bottom row first as GL renders it; `camera`: {near, far, fovY (degrees)}; `color`: the scene's
    // colour texture (needed unless output is 'ao'); `normal`: view-space normals * 0.5 + 0.5
    // (optional: better normals than from depth); `target`: a framebuffer, null for the canvas.
    render(depth, camera, { color = null, normal = null, target = null } = {}) {
      if (!depth) throw new Error('lutao: render(depth, camera) needs your depth texture');
      if (!color && params.output !== 'ao') {
        throw new Error(`lutao: output '${params.output}' needs { color } (your scene's colour texture); or setParameters({ output: 'ao' })`);
      }
      const cam = effect.checkCamera(camera, { ...conventions, api: apiName });
      used = { reversedZ: cam.reversedZ, logarithmic: cam.logarithmic, orthographic: cam.orthographic };
      checkDepthBits(gl, depth, cam, depthBits);
      const images = { depth, normal, color };
      for (const step of effect.plan(params, size.width, size.height)) {
        const name = passName(step, !!normal);
        const pass = passFor(name);
        for (const [slot, from] of Object.entries(effect.bindings(step, pass.contract))) {
          const img = images[from];
          if (img === undefined || img === null) {
            if (slot === '_NormalTex') continue;
            throw new Error(`lutao: ${name} needs ${from} for ${slot}`);
          }
          pass.bind(slot, img);
        }
        pass.setUniforms(effect.uniforms(step, pass.contract, params, camera, { ...conventions, api: apiName }));
        if (step.out === 'frame') {
          pass.draw({ framebuffer: target, width: step.width, height: step.height });
        } else {
          const t = targetFor(step.out, step.width, step.height);
          pass.draw({ framebuffer: t.framebuffer, width: t.width, height: t.height });
          images[step.out] = t.texture;
        }
      }
    },
    // What a pass wrote in the last frame (gbuffer, ao, ao_full, ao_blurred), RGBA floats in 0..1,
    // row 0 = bottom: for tests and for looking at the AO alone.
    read(name) {
      const t = targets[name];
      if (!t) throw new Error(`lutao: nothing named ${name} was drawn; drawn: ${Object.keys(targets).join(', ')}`);
      const saved = saveState(gl, []);
      gl.bindFramebuffer(gl.FRAMEBUFFER, t.framebuffer);
      let out;
      if (t.fmt.read === 'float') {
        out = new Float32Array(t.width * t.height * 4);
        gl.readPixels(0, 0, t.width, t.height, gl.RGBA, gl.FLOAT, out);
      } else {
        const px = new Uint8Array(t.width * t.height * 4);
        gl.readPixels(0, 0, t.width, t.height, gl.RGBA, gl.UNSIGNED_BYTE, px);
        out = Float32Array.from(px, (v) => v / 255);
      }
      restoreState(gl, saved);
      return { width: t.width, height: t.height, data: out };
    },
    dispose() {
      for (const p of Object.values(passes)) p.dispose();
      for (const t of Object.values(targets)) freeTarget(gl, t);
      targets = {};
    },
  };
  // Parameters as properties (ao.radius = 3) and a sealed object: a mistyped property (ao.raduis = 3)
  // throws instead of changing nothing.
  effect.parameterProperties(api, () => params, api.setParameters, b.contract);
  return effect.guarded(api, 'the AO effect');
}
