// Grey-level, metric-depth and (for colour cameras) RGB rendering of the extruded doorsim
// world. Target 0 (R8Unorm): shaded grey level. Target 1 (R32Uint): the f32 bits of the depth
// along the optical axis in metres (0 where nothing was drawn), because R32Float is not
// renderable on every backend and depth buffers cannot be copied on GL. The least
// significant mantissa bit of a depth texel is 1 on specular (metal) surfaces, where a
// structured-light sensor gets no return (one ulp: under 0.5 µm up to 8 m).
// Target 2 (Rgba8Unorm, the fs_colour entry point only): the grey shade times the
// material's colour at unit luma, so its luma is the grey level up to clamping.

const MAX_POINT_LIGHTS: u32 = 8u;

struct Uniforms {
    clip_from_world: mat4x4<f32>,
    optical_from_world: mat4x4<f32>,
    // Direction the directional light travels, world frame (xyz); w unused.
    light_dir: vec4<f32>,
    // ambient, directional strength, exposure, unused.
    params: vec4<f32>,
    // Point lights: position in the world frame, metres (xyz); intensity (w), the
    // irradiance on a facing surface 1 m away, in units of the directional light.
    points: array<vec4<f32>, MAX_POINT_LIGHTS>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // albedo, texture amplitude, emission, specular (0 or 1).
    @location(2) material: vec4<f32>,
    // The material's colour at unit luma (rgb); w unused.
    @location(3) colour: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    // Ambient and directional light on the flat face, times the albedo and exposure,
    // plus the face's own emission times the exposure.
    @location(1) shade: f32,
    @location(2) @interpolate(flat) texture: f32,
    // Depth along the optical axis, metres: affine in the world position, so the
    // perspective-correct interpolation is exact.
    @location(3) optical_z: f32,
    @location(4) @interpolate(flat) normal: vec3<f32>,
    // Albedo times exposure, for the point lights.
    @location(5) @interpolate(flat) albedo: f32,
    @location(6) @interpolate(flat) specular: u32,
    @location(7) @interpolate(flat) colour: vec3<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = u.clip_from_world * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    let diffuse = max(dot(v.normal, -u.light_dir.xyz), 0.0);
    let exposure = u.params.z;
    out.albedo = v.material.x * exposure;
    out.shade = out.albedo * (u.params.x + u.params.y * diffuse) + v.material.z * exposure;
    out.texture = v.material.y;
    out.optical_z = (u.optical_from_world * vec4<f32>(v.position, 1.0)).z;
    out.normal = v.normal;
    out.specular = select(0u, 1u, v.material.w > 0.5);
    out.colour = v.colour.xyz;
    return out;
}

// A hash of an integer lattice cell to [0, 1).
fn hash_cell(c: vec3<f32>) -> f32 {
    let i = bitcast<vec3<u32>>(vec3<i32>(c));
    var h = (i.x * 73856093u) ^ (i.y * 19349663u) ^ (i.z * 83492791u);
    h = (h ^ (h >> 13u)) * 1274126177u;
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

struct FragmentOut {
    @location(0) grey: vec4<f32>,
    @location(1) depth_bits: u32,
};

struct ColourOut {
    @location(0) grey: vec4<f32>,
    @location(1) depth_bits: u32,
    @location(2) colour: vec4<f32>,
};

// The procedural texture's gain at the fragment: a 2.5 cm stipple and a slow 40 cm
// variation, so that faces carry texture while edges and corners stay where the geometry
// puts them.
fn texture_gain(f: VertexOut) -> f32 {
    let fine = hash_cell(floor(f.world * 40.0)) - 0.5;
    let coarse = hash_cell(floor(f.world * 2.5) + 17.0) - 0.5;
    return 1.0 + f.texture * (0.6 * fine + 0.4 * coarse);
}

// The grey and depth targets from the textured shade at the fragment.
fn finish(f: VertexOut, textured: f32) -> FragmentOut {
    var out: FragmentOut;
    out.grey = vec4<f32>(clamp(textured, 0.0, 1.0), 0.0, 0.0, 1.0);
    out.depth_bits = (bitcast<u32>(f.optical_z) & 0xfffffffeu) | f.specular;
    return out;
}

// Point lights in the scene: a pipeline constant, so that the loop below has a fixed trip
// count a software rasteriser unrolls (a uniform bound, even of zero, halves its speed).
override POINT_LIGHTS: u32 = 0u;

// The shade with the point lights added: Lambertian, inverse-square falloff, no shadows.
fn lit(f: VertexOut) -> f32 {
    var shade = f.shade;
    for (var i = 0u; i < POINT_LIGHTS; i++) {
        let to_light = u.points[i].xyz - f.world;
        let d2 = max(dot(to_light, to_light), 0.01);
        let facing = max(dot(f.normal, to_light), 0.0) * inverseSqrt(d2);
        shade += f.albedo * u.points[i].w * facing / d2;
    }
    return shade;
}

@fragment
fn fs_main(f: VertexOut) -> FragmentOut {
    return finish(f, lit(f) * texture_gain(f));
}

// The grey and depth targets and the colour one.
@fragment
fn fs_colour(f: VertexOut) -> ColourOut {
    let textured = lit(f) * texture_gain(f);
    let grey = finish(f, textured);
    var out: ColourOut;
    out.grey = grey.grey;
    out.depth_bits = grey.depth_bits;
    out.colour = vec4<f32>(clamp(textured * f.colour, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
    return out;
}
