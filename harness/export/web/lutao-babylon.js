// lutao-babylon.js -- lutao's AO in Babylon.js (9.35.0, the version the bundle is tested with), as
// Babylon's users import it: the @babylonjs/core ES modules, public API only, no globals. A
// post-process render pipeline, as Babylon's own SSAO2RenderingPipeline is:
//
//   import { LutaoAORenderingPipeline } from './lutao/lutao-babylon.js';
//   const ao = new LutaoAORenderingPipeline('lutaoAO', scene, camera, { radius: 0.5 });
//   await ao.ready;
//   ao.radius = 0.8;                                   // as ao.setParameters({ radius: 0.8 })
//   ao.output = LutaoAORenderingPipeline.OUTPUT.AO;    // the AO alone
//
// It turns on the scene's PrePassRenderer (its screen-space depth: the scene's one render), or
// renders the depth itself where there is none, and draws the G-buffer, the AO, the blur and the
// composite as post-processes of the camera. The deep imports below are the modules Babylon's
// tree-shaking docs name (each with its side effects: the scene components it adds to Scene); a
// bundler resolves them, a page without one maps `@babylonjs/core/` in an import map (README).
// The `babylonjs` script-tag build: lutao-babylon-umd.js.

import { Constants } from '@babylonjs/core/Engines/constants.js';
import { ShaderStore } from '@babylonjs/core/Engines/shaderStore.js';
import '@babylonjs/core/Engines/Extensions/engine.readTexture.js';
import { BaseTexture } from '@babylonjs/core/Materials/Textures/baseTexture.js';
import { RawTexture } from '@babylonjs/core/Materials/Textures/rawTexture.js';
import { EffectRenderer, EffectWrapper } from '@babylonjs/core/Materials/effectRenderer.js';
import { ShaderLanguage } from '@babylonjs/core/Materials/shaderLanguage.js';
import { Color4 } from '@babylonjs/core/Maths/math.color.js';
import { PostProcess } from '@babylonjs/core/PostProcesses/postProcess.js';
import { PostProcessRenderEffect } from '@babylonjs/core/PostProcesses/RenderPipeline/postProcessRenderEffect.js';
import { PostProcessRenderPipeline } from '@babylonjs/core/PostProcesses/RenderPipeline/postProcessRenderPipeline.js';
import '@babylonjs/core/PostProcesses/RenderPipeline/postProcessRenderPipelineManagerSceneComponent.js';
import '@babylonjs/core/Rendering/depthRendererSceneComponent.js';
import '@babylonjs/core/Rendering/prePassRendererSceneComponent.js';
import { lutaoBabylon } from './lutao-babylon-umd.js';

// The namespace the glue is written against: exactly the classes it uses, from these modules.
const api = lutaoBabylon({ Constants, ShaderStore, BaseTexture, RawTexture, EffectRenderer, EffectWrapper, ShaderLanguage,
                           Color4, PostProcess, PostProcessRenderEffect, PostProcessRenderPipeline });

export const { LutaoAORenderingPipeline, OUTPUT, DEPTH_SOURCES, uniformsFromCamera } = api;
// One program alone, on these modules: createPostProcess(camera, program, inputs, options),
// createEffect(engine, program, inputs), rawTexture(sceneOrEngine, slot, image, format, sampler).
export const { createPostProcess, createEffect, rawTexture } = api;
