"""The Unity bundle's files as text: ShaderLab wrappers, the C# image effect, the LUT's import
settings and the paper's figure-4 bake as an editor script."""

from __future__ import annotations

import lutgen

from ..toolchain.variants import Variant

README = """# lutao SSAO for Unity, built-in render pipeline ({ssao})

Copy this folder into `Assets/`. Add `LutaoSSAO` to the camera and give it `Textures/lut.png`.

- `Shaders/LutaoSSAO.shader` includes the canonical HLSL (`Shaders/*.hlsl*`, lutao's sources) after
  Unity's own UnityCG.cginc: lutao's copies of the DepthNormals codec and `_ProjectionParams` step
  aside (`#ifndef UNITY_CG_INCLUDED`), the precision macro is `ssao_real` (no clash with SRP's `real`).
- The vertex stage is Unity's (`UnityObjectToClipPos`, `appdata_img`): `Graphics.Blit` draws a 0..1
  quad, not lutao's [-1, 1] one.
- `LutaoSSAO.cs` sets `DepthTextureMode.DepthNormals`, computes the uniforms from the camera and the
  radius (world units) every frame, runs SSAO, the 4x4 depth-aware blur, and multiplies the image.
- `Textures/lut.png.meta` keeps the LUT as data: not sRGB, no mipmaps, Point filter, no compression,
  alpha from input and not transparency, no NPOT scaling. Unity's defaults destroy the sign code.
- `Editor/LutaoBakeLUT.cs` is the paper's bake (figure 4) as a menu item
  (Tools > lutao > Bake LUT from noise): give it `Textures/noise.png` to reproduce `lut.png`.

Unity itself did not run here: the shader program is compiled by glslang's HLSL front end under a
UnityCG-shaped prelude (lutao's tests); the C#, ShaderLab and the import settings are unchecked.
"""

BLUR_SHADER = """Shader "Hidden/Lutao/Blur"
{
    Properties { _AOTex ("AO", 2D) = "white" {} }
    SubShader
    {
        Cull Off ZWrite Off ZTest Always
        Pass
        {
            CGPROGRAM
            #pragma vertex vert
            #pragma fragment main
            #pragma target 3.0
            #include "UnityCG.cginc"
            #include "ssao_blur.hlsl"
            v2f vert(appdata_img v)
            {
                v2f o;
                o.pos = UnityObjectToClipPos(v.vertex);
                o.scrPos = v.texcoord.xy;
                return o;
            }
            ENDCG
        }
    }
}
"""

COMPOSITE_SHADER = """Shader "Hidden/Lutao/Composite"
{
    Properties { _MainTex ("Image", 2D) = "white" {} _AOTex ("AO", 2D) = "white" {} }
    SubShader
    {
        Cull Off ZWrite Off ZTest Always
        Pass
        {
            CGPROGRAM
            #pragma vertex vert_img
            #pragma fragment frag
            #include "UnityCG.cginc"
            sampler2D _MainTex;
            sampler2D _AOTex;
            fixed4 frag(v2f_img i) : SV_Target
            {
                return tex2D(_MainTex, i.uv) * tex2D(_AOTex, i.uv).r;
            }
            ENDCG
        }
    }
}
"""


def _defines(v: Variant) -> str:
    return "".join(f"            #define {k} {val}\n" for k, val in sorted(v.defines.items()))


def shader(name: str, v: Variant) -> str:
    lut = name == "ssao_lut"
    tex = ('        _SampleTex ("LUT (lutao bake: Point, no mipmaps, not sRGB)", 2D) = "white" {}\n' if lut else
           '        _NoiseTex ("Noise (16x16 random vectors)", 2D) = "gray" {}\n')
    return f"""Shader "Hidden/Lutao/SSAO"
{{
    // {v.doc}
    Properties
    {{
{tex}        _SampleRange ("Sample range = 2048 R / (2 far tan(fov/2))", Float) = 98.354
        _Area ("Area = 2048 R / far", Float) = 102.4
        _Falloff ("Falloff = 2048 * 0.02 R / far", Float) = 2.048
        _NoiseFactor ("Noise factor = width / noise size", Float) = 120
    }}
    SubShader
    {{
        Cull Off ZWrite Off ZTest Always
        Pass
        {{
            CGPROGRAM
            #pragma vertex vert
            #pragma fragment main
            #pragma target 3.0
{_defines(v)}            #include "UnityCG.cginc"
            #include "{name}.hlsl"
            // Graphics.Blit draws a 0..1 quad: Unity's vertex transform, lutao's v2f.
            v2f vert(appdata_img v)
            {{
                v2f o;
                o.pos = UnityObjectToClipPos(v.vertex);
                o.scrPos = v.texcoord.xy;
                return o;
            }}
            ENDCG
        }}
    }}
}}
"""


COMPONENT_CS = """using UnityEngine;

// lutao SSAO ({name}, {samples} samples) as a built-in pipeline image effect: SSAO, the 4x4
// depth-aware blur, then the image times AO. Uniforms follow lutao's contract (contract.toml).
[ExecuteInEditMode, RequireComponent(typeof(Camera))]
public class LutaoSSAO : MonoBehaviour
{{
    [Tooltip("Textures/lut.png (or noise.png for the original); import settings in its .meta")]
    public Texture2D lookup;
    [Tooltip("AO radius in world units")]
    public float radius = 0.5f;
    public bool blur = true;
    Material ssao, blurMat, composite;

    void OnEnable()
    {{
        GetComponent<Camera>().depthTextureMode |= DepthTextureMode.DepthNormals;
    }}

    static Material Make(string shader)
    {{
        var s = Shader.Find(shader);
        return s != null && s.isSupported ? new Material(s) {{ hideFlags = HideFlags.HideAndDontSave }} : null;
    }}

    RenderTexture Temp(RenderTexture like)
    {{
        var rt = RenderTexture.GetTemporary(like.width, like.height, 0, RenderTextureFormat.ARGB32,
                                            RenderTextureReadWrite.Linear);
        rt.filterMode = FilterMode.Point;
        return rt;
    }}

    void OnRenderImage(RenderTexture src, RenderTexture dst)
    {{
        if (ssao == null) ssao = Make("Hidden/Lutao/SSAO");
        if (blurMat == null) blurMat = Make("Hidden/Lutao/Blur");
        if (composite == null) composite = Make("Hidden/Lutao/Composite");
        if (ssao == null || composite == null || lookup == null) {{ Graphics.Blit(src, dst); return; }}
        var cam = GetComponent<Camera>();
        float far = cam.farClipPlane;
        float tanHalf = Mathf.Tan(0.5f * cam.fieldOfView * Mathf.Deg2Rad);
        ssao.SetFloat("_SampleRange", 2048f * radius / (2f * far * tanHalf));
        ssao.SetFloat("_Area", 2048f * radius / far);
        ssao.SetFloat("_Falloff", 2048f * 0.02f * radius / far);
        ssao.SetFloat("_NoiseFactor", src.width / {noise}f);
        // The horizon variants rebuild view positions: the frustum at unit depth and the texel size.
        ssao.SetVector("_CameraParams", new Vector4(tanHalf * cam.aspect, tanHalf, 1f / src.width, 1f / src.height));
        ssao.SetTexture("{tex}", lookup);
        var ao = Temp(src);
        Graphics.Blit(src, ao, ssao);
        var result = ao;
        if (blur && blurMat != null)
        {{
            result = Temp(src);
            blurMat.SetTexture("_AOTex", ao);
            blurMat.SetVector("_AOTexelSize", new Vector4(1f / ao.width, 1f / ao.height, ao.width, ao.height));
            Graphics.Blit(ao, result, blurMat);
        }}
        composite.SetTexture("_AOTex", result);
        Graphics.Blit(src, dst, composite);
        if (result != ao) RenderTexture.ReleaseTemporary(result);
        RenderTexture.ReleaseTemporary(ao);
    }}
}}
"""


def component(name: str, v: Variant) -> str:
    return COMPONENT_CS.format(name=name, samples=v.samples, noise=f"{float(v.noise_size):.1f}",
                               tex="_SampleTex" if name == "ssao_lut" else "_NoiseTex")


def _kernel_cs() -> str:
    rows = [f"        new Vector3({x:.4f}f, {y:.4f}f, {z:.4f}f)," for x, y, z in lutgen.PAPER_KERNEL]
    return "\n".join(rows)


BAKE_SCRIPT = """using System.IO;
using UnityEditor;
using UnityEngine;

// The paper's LUT bake (figure 4), as written there: each of the 16 kernel vectors reflected about
// the raw noise colour, |ray| in RGB, the sign code 4*(x<0) + 2*(y<0) + (z<0) over 256 in alpha.
public static class LutaoBakeLUT
{
    static readonly Vector3[] sample_sphere16 = {
""" + _kernel_cs() + """
    };

    [MenuItem("Tools/lutao/Bake LUT from noise")]
    static void Bake()
    {
        var noise = Selection.activeObject as Texture2D;
        if (noise == null) { Debug.LogError("lutao: select the 16x16 noise texture (Read/Write enabled) first"); return; }
        var ray_texture = new Texture2D(256, 16, TextureFormat.RGBA32, false, true);
        for (int iSam = 0; iSam < 16; iSam++)
        {
            for (int x = 0; x < 16; x++)
            {
                for (int y = 0; y < 16; y++)
                {
                    Color _noise = noise.GetPixel(x, y);
                    Vector3 random = new Vector3(_noise.r, _noise.g, _noise.b);
                    Vector3 ray = sample_sphere16[iSam] - (2.0f * random * Vector3.Dot(sample_sphere16[iSam], random));
                    float fSign = 4 * (ray.x < 0 ? 1 : 0) + 2 * (ray.y < 0 ? 1 : 0) + (ray.z < 0 ? 1 : 0);
                    Color _col = new Color(Mathf.Abs(ray.x), Mathf.Abs(ray.y), Mathf.Abs(ray.z), fSign / 256.0f);
                    ray_texture.SetPixel((iSam % 16) * 16 + x, (iSam / 16) * 16 + y, _col);
                }
            }
        }
        string path = EditorUtility.SaveFilePanelInProject("Save LUT", "lut", "png", "Where to write the LUT");
        if (string.IsNullOrEmpty(path)) return;
        File.WriteAllBytes(path, ray_texture.EncodeToPNG());
        AssetDatabase.ImportAsset(path);
        var imp = (TextureImporter)AssetImporter.GetAtPath(path);
        imp.sRGBTexture = false; imp.mipmapEnabled = false; imp.filterMode = FilterMode.Point;
        imp.textureCompression = TextureImporterCompression.Uncompressed; imp.alphaIsTransparency = false;
        imp.alphaSource = TextureImporterAlphaSource.FromInput; imp.npotScale = TextureImporterNPOTScale.None;
        imp.SaveAndReimport();
    }
}
"""


def texture_meta(guid: str, fmt: str) -> str:
    # TextureImporter fields by their Unity YAML names; textureFormat 4 = RGBA32, 17 = RGBAHalf.
    tf = 17 if fmt == "rgba16f" else 4
    return f"""fileFormatVersion: 2
guid: {guid}
TextureImporter:
  serializedVersion: 12
  mipmaps:
    mipMapMode: 0
    enableMipMap: 0
    sRGBTexture: 0
    linearTexture: 1
  isReadable: 1
  textureFormat: {tf}
  maxTextureSize: 2048
  textureSettings:
    serializedVersion: 2
    filterMode: 0
    aniso: 0
    mipBias: 0
    wrapU: 0
    wrapV: 0
    wrapW: 0
  nPOTScale: 0
  lightmap: 0
  compressionQuality: 100
  alphaUsage: 1
  alphaIsTransparency: 0
  textureType: 0
  textureShape: 1
  platformSettings:
  - serializedVersion: 3
    buildTarget: DefaultTexturePlatform
    maxTextureSize: 2048
    resizeAlgorithm: 0
    textureFormat: {tf}
    textureCompression: 0
    compressionQuality: 100
    crunchedCompression: 0
    overridden: 0
  userData:
  assetBundleName:
  assetBundleVariant:
"""
