// Frame times in the browser: chains of passes (lutao's programs through the bundles' own WebGL
// module; later other engines' effects) drawn in interleaved rounds on one WebGL 2 context, each
// round every chain in turn. Two clocks: the wall clock around the draws and a one-pixel readPixels
// (which waits for the GPU), and EXT_disjoint_timer_query_webgl2 where the browser has it.
import { createPass } from '/web/lutao-webgl.js';

function decode(b64, dtype) {
  const bin = atob(b64);
  const u8 = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
  return dtype === 'float32' ? new Float32Array(u8.buffer) : dtype === 'float16' ? new Uint16Array(u8.buffer) : u8;
}

function target(gl, w, h) {
  const tex = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, w, h, 0, gl.RGBA, gl.FLOAT, null);
  for (const p of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) gl.texParameteri(gl.TEXTURE_2D, p, gl.NEAREST);
  const fb = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
  return { tex, fb, w, h };
}

// A chain of lutao programs: each pass's inputs are uploads, or `@N`: the output of pass N.
function lutaoChain(gl, chain) {
  const outs = [];
  const passes = chain.passes.map((p) => {
    const pass = createPass(gl, p.program, p.sources);
    for (const t of p.textures) {
      if (t.from !== undefined) continue;
      pass.upload(t.name, { width: t.width, height: t.height, data: decode(t.data, t.dtype) }, t.format, t.sampler);
    }
    pass.setUniforms(p.uniforms);
    const out = target(gl, p.width, p.height);
    outs.push(out);
    return { pass, p, out };
  });
  for (const { pass, p } of passes) for (const t of p.textures) if (t.from !== undefined) pass.bind(t.name, outs[t.from].tex);
  return {
    draw() { for (const { pass, p, out } of passes) pass.draw({ framebuffer: out.fb, width: p.width, height: p.height }); },
    output: outs[outs.length - 1],
  };
}

window.lutaoTime = async (a) => {
  const canvas = document.createElement('canvas');
  canvas.width = a.width;
  canvas.height = a.height;
  const gl = canvas.getContext('webgl2', { antialias: false, preserveDrawingBuffer: false });
  if (!gl.getExtension('EXT_color_buffer_float')) throw new Error('no EXT_color_buffer_float');
  const tq = gl.getExtension('EXT_disjoint_timer_query_webgl2');
  const chains = a.chains.map((c) => ({ name: c.name, ...lutaoChain(gl, c) }));
  const px = new Float32Array(4);
  const finish = (c) => { gl.bindFramebuffer(gl.FRAMEBUFFER, c.output.fb); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.FLOAT, px); };
  // Warm-up: every program compiled and drawn once before any clock runs.
  for (const c of chains) { c.draw(); finish(c); }
  const wall = Object.fromEntries(chains.map((c) => [c.name, []]));
  const gpu = Object.fromEntries(chains.map((c) => [c.name, []]));
  const queries = [];
  for (let r = 0; r < a.rounds; r++) {
    // Interleaved, the order turned each round: a slow moment of the machine is shared out.
    const order = chains.map((_, i) => chains[(i + r) % chains.length]);
    for (const c of order) {
      let q = null;
      if (tq) { q = gl.createQuery(); gl.beginQuery(tq.TIME_ELAPSED_EXT, q); }
      const t0 = performance.now();
      for (let k = 0; k < a.frames; k++) c.draw();
      finish(c);
      const ms = (performance.now() - t0) / a.frames;
      if (q) { gl.endQuery(tq.TIME_ELAPSED_EXT); queries.push([c.name, q]); }
      wall[c.name].push(ms);
    }
  }
  if (tq) {
    for (const [name, q] of queries) {
      while (!gl.getQueryParameter(q, gl.QUERY_RESULT_AVAILABLE)) await new Promise((res) => setTimeout(res, 1));
      if (!gl.getParameter(tq.GPU_DISJOINT_EXT)) gpu[name].push(gl.getQueryParameter(q, gl.QUERY_RESULT) / 1e6 / a.frames);
    }
  }
  return { wall, gpu: tq ? gpu : null, renderer: gl.getParameter(gl.RENDERER) };
};
