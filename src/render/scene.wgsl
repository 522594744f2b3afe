// Ballast's viewport: spheres as ray-cast impostors with true depth, stones as
// instanced flat-shaded meshes, walls as flat-shaded triangles, load paths as camera-facing ribbons. Colours arrive
// as sRGB, are lit in linear light and written sRGB-encoded into an
// Rgba8Unorm target (the same texture serves egui and PNG export).

struct Globals {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;

fn to_linear(c: vec3<f32>) -> vec3<f32> {
    return pow(c, vec3<f32>(2.2));
}

fn to_srgb(c: vec3<f32>) -> vec3<f32> {
    return pow(clamp(c, vec3<f32>(0.0), vec3<f32>(1.0)), vec3<f32>(1.0 / 2.2));
}

// Lambert with a head light and a key light, plus a little ambient.
fn shade(colour: vec3<f32>, n: vec3<f32>, view_dir: vec3<f32>) -> vec3<f32> {
    let key = max(dot(n, normalize(g.light.xyz)), 0.0);
    let head = max(dot(n, view_dir), 0.0);
    let lin = to_linear(colour) * (0.18 + 0.55 * key + 0.35 * head);
    return to_srgb(lin);
}

// ---- spheres ---------------------------------------------------------------

struct SphereIn {
    @location(0) centre: vec3<f32>,
    @location(1) radius: f32,
    @location(2) colour: vec4<f32>,
};

struct SphereOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) @interpolate(flat) centre: vec3<f32>,
    @location(2) @interpolate(flat) radius: f32,
    @location(3) @interpolate(flat) colour: vec4<f32>,
};

@vertex
fn sphere_vs(@builtin(vertex_index) vi: u32, s: SphereIn) -> SphereOut {
    let corner = vec2<f32>(f32(vi & 1u) * 2.0 - 1.0, f32((vi >> 1u) & 1u) * 2.0 - 1.0);
    let to_eye = g.eye.xyz - s.centre;
    let d = max(length(to_eye), 1e-6);
    let f = to_eye / d;
    var up = vec3<f32>(0.0, 0.0, 1.0);
    if abs(f.z) > 0.99 {
        up = vec3<f32>(0.0, 1.0, 0.0);
    }
    let right = normalize(cross(up, f));
    let up2 = cross(f, right);
    // the quad through the centre that holds the sphere's silhouette cone
    let grow = d / sqrt(max(d * d - s.radius * s.radius, 1e-12));
    let world = s.centre + (corner.x * right + corner.y * up2) * s.radius * min(grow, 8.0);
    var out: SphereOut;
    out.clip = g.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.centre = s.centre;
    out.radius = s.radius;
    out.colour = s.colour;
    return out;
}

struct SphereFrag {
    @location(0) colour: vec4<f32>,
    @builtin(frag_depth) depth: f32,
};

@fragment
fn sphere_fs(v: SphereOut) -> SphereFrag {
    let dir = normalize(v.world - g.eye.xyz);
    let oc = g.eye.xyz - v.centre;
    let b = dot(oc, dir);
    let c = dot(oc, oc) - v.radius * v.radius;
    let h = b * b - c;
    if h < 0.0 {
        discard;
    }
    let t = -b - sqrt(h);
    let hit = g.eye.xyz + t * dir;
    let n = (hit - v.centre) / v.radius;
    let clip = g.view_proj * vec4<f32>(hit, 1.0);
    var out: SphereFrag;
    out.colour = vec4<f32>(shade(v.colour.rgb, n, -dir), 1.0);
    out.depth = clip.z / clip.w;
    return out;
}

// ---- walls -----------------------------------------------------------------

struct MeshIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) one_sided: f32,
    @location(3) colour: vec4<f32>,
};

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) @interpolate(flat) normal: vec3<f32>,
    @location(2) @interpolate(flat) one_sided: f32,
    @location(3) @interpolate(flat) colour: vec4<f32>,
};

@vertex
fn mesh_vs(m: MeshIn) -> MeshOut {
    var out: MeshOut;
    out.clip = g.view_proj * vec4<f32>(m.position, 1.0);
    out.world = m.position;
    out.normal = m.normal;
    out.one_sided = m.one_sided;
    out.colour = m.colour;
    return out;
}

@fragment
fn mesh_fs(v: MeshOut) -> @location(0) vec4<f32> {
    let view_dir = normalize(g.eye.xyz - v.world);
    var n = v.normal;
    if dot(n, view_dir) < 0.0 {
        if v.one_sided > 0.5 {
            discard;
        }
        n = -n;
    }
    return vec4<f32>(shade(v.colour.rgb, n, view_dir), 1.0);
}

// ---- stones ----------------------------------------------------------------

struct StoneIn {
    @location(0) position: vec3<f32>,
    @location(1) rotation: vec4<f32>,
    @location(2) centre: vec3<f32>,
    @location(3) scale: f32,
    @location(4) colour: vec4<f32>,
};

struct StoneOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) @interpolate(flat) colour: vec4<f32>,
};

// `v` turned by the unit quaternion `q` (x, y, z, w).
fn rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

// A surface vertex in its clump's frame placed at the clump's pose (the
// pipeline culls the faces turned away: the surface is closed).
@vertex
fn stone_vs(s: StoneIn) -> StoneOut {
    let world = s.centre + rotate(s.rotation, s.position * s.scale);
    var out: StoneOut;
    out.clip = g.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.colour = s.colour;
    return out;
}

// Flat shading: the triangle's plane is what the position's screen-space
// derivatives span; its normal is turned towards the eye.
@fragment
fn stone_fs(v: StoneOut) -> @location(0) vec4<f32> {
    let view_dir = normalize(g.eye.xyz - v.world);
    var n = normalize(cross(dpdx(v.world), dpdy(v.world)));
    if dot(n, view_dir) < 0.0 {
        n = -n;
    }
    return vec4<f32>(shade(v.colour.rgb, n, view_dir), 1.0);
}

// ---- load paths ------------------------------------------------------------

struct SegmentIn {
    @location(0) from_point: vec3<f32>,
    @location(1) width: f32,
    @location(2) to_point: vec3<f32>,
    @location(3) force: f32,
    @location(4) colour: vec4<f32>,
};

struct SegmentOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) colour: vec4<f32>,
};

@vertex
fn segment_vs(@builtin(vertex_index) vi: u32, s: SegmentIn) -> SegmentOut {
    let along = f32(vi & 1u);
    let side = f32((vi >> 1u) & 1u) * 2.0 - 1.0;
    let p = mix(s.from_point, s.to_point, along);
    let axis = s.to_point - s.from_point;
    var across = cross(axis, g.eye.xyz - p);
    let len = length(across);
    if len > 1e-12 {
        across = across / len;
    }
    var out: SegmentOut;
    out.clip = g.view_proj * vec4<f32>(p + 0.5 * s.width * side * across, 1.0);
    out.colour = s.colour;
    return out;
}

@fragment
fn segment_fs(v: SegmentOut) -> @location(0) vec4<f32> {
    return vec4<f32>(v.colour.rgb, 1.0);
}
