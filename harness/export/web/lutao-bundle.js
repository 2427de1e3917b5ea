// lutao-bundle.js -- load an exported bundle (contract.json, shaders/, lut.bin, noise.bin) over fetch.
// No dependencies.
//
//   const b = await loadBundle(new URL('./', import.meta.url));
//   const p = b.program('ssao_lut', 'es300');      // shader[.variant], target
//   createPass(gl, p.contract, p.sources) ...       // lutao-webgl.js / lutao-webgpu.js

export async function loadBundle(base) {
  const url = (f) => new URL(f, base);
  const get = async (f) => {
    const r = await fetch(url(f));
    if (!r.ok) throw new Error(`lutao: ${url(f)}: ${r.status} ${r.statusText}`);
    return r;
  };
  const contract = await (await get('contract.json')).json();
  const sources = {};
  for (const [key, p] of Object.entries(contract.programs)) {
    sources[key] = { vertex: await (await get(p.stages.vertex.file)).text(),
                     fragment: await (await get(p.stages.fragment.file)).text() };
  }
  const binary = async (d) => {
    if (!d) return null;
    const buf = await (await get(d.file)).arrayBuffer();
    return { width: d.width, height: d.height, format: d.format,
             data: d.dtype === 'float16' ? new Uint16Array(buf) : new Uint8Array(buf) };
  };
  const lut = await binary(contract.lut);
  const noise = await binary(contract.noise);
  return {
    contract, sources, lut, noise,
    // `name` is shader or shader.variant; `target` es100 | es300 | wgsl.
    program(name, target) {
      const [shader, variant = 'default'] = name.split(/\.(.*)/s).filter(Boolean);
      const key = `${shader}.${variant}.${target}`;
      const c = contract.programs[key];
      if (!c) throw new Error(`lutao: the bundle has no ${key}; it has ${Object.keys(contract.programs).join(', ')}`);
      return { key, contract: c, sources: sources[key] };
    },
  };
}

// A matrix uniform given as HLSL writes it, row after row, as the columns its program reads
// (`matrix_order` of the manifest: its columns are the HLSL `rows`, or the HLSL `columns`).
export function matrixColumns(type, order, values) {
  const m = /mat([234])(?:x([234]))?/.exec(type ?? '');
  const cols = Number(m[1]);
  const rows = Number(m[2] ?? m[1]);
  if (values.length !== cols * rows) throw new Error(`lutao: a ${type} takes ${cols * rows} values, row after row`);
  const h = Array.from({ length: cols }, (_, i) => values.slice(i * rows, (i + 1) * rows));
  return order === 'columns' ? Array.from({ length: rows }, (_, c) => h.map((r) => r[c])) : h;
}

// The bytes of a uniform block (a WebGL 2 UBO, a WebGPU uniform buffer) from named values, by the
// manifest's layout: each member at its byte `offset`; an array (`count`) element after element
// `stride` bytes apart (16 in every HLSL cbuffer and in WGSL); integers written as integers.
export function packUniformBlock(members, values, size) {
  const buf = new Float32Array(Math.ceil(Math.max(16, size) / 16) * 4);
  const ints = new Int32Array(buf.buffer);
  for (const m of members) {
    const v = values[m.member] ?? m.default;
    if (v === undefined) continue;
    const a = [].concat(v);
    const dst = /^(int|uint|ivec|uvec|i32|u32|vec[234]<[iu]32>|vec[234][iu]$|bool)/.test(m.type ?? '') ? ints : buf;
    if (m.matrix_order) {
      matrixColumns(m.type, m.matrix_order, a).forEach((col, i) => dst.set(col, (m.offset + i * (m.matrix_stride ?? 16)) / 4));
      continue;
    }
    if (!m.count) {
      dst.set(a, m.offset / 4);
      continue;
    }
    const per = a.length / m.count;
    for (let i = 0; i < m.count; i++) dst.set(a.slice(i * per, (i + 1) * per), (m.offset + i * (m.stride ?? 16)) / 4);
  }
  return buf;
}
