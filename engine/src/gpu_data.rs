//! CPU mirrors of the shaders' buffer layouts (shaders/include/frame.glsl), in f32.
use glam::{DMat3, DMat4, Mat4, Vec4};

use crate::prepare::PreparedScene;
use crate::scene::{LightKind, MAX_LIGHTS};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GpuLight {
    pub position: Vec4,
    pub intensity: Vec4,
}

/// std140 `Frame` uniform block.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpuFrame {
    pub proj: Mat4,
    pub ambient: Vec4,
    pub screen: Vec4,
    pub counts: [u32; 4],
    pub lights: [GpuLight; MAX_LIGHTS],
}

/// std430 `Object` record.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpuObject {
    pub model_view: Mat4,
    pub normal_matrix: Mat4,
    pub ka: Vec4,
    pub kd: Vec4,
    pub ks_shininess: Vec4,
}

/// Interleaved vertex: position, normal (object space).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpuVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// The frame block for a render target of `width` x `height` (the scene's size times the
/// supersampling factor).
pub fn frame(scene: &PreparedScene, width: u32, height: u32) -> GpuFrame {
    let (sx, sy) = scene.camera.ray_scale(width, height);
    let mut lights = [GpuLight::default(); MAX_LIGHTS];
    for (dst, l) in lights.iter_mut().zip(&scene.lights) {
        let (p, w) = match l.kind {
            LightKind::Directional(d) => (scene.view.transform_vector3(d).normalize(), 0.0),
            LightKind::Point(p) => (scene.view.transform_point3(p), 1.0),
        };
        dst.position = Vec4::new(p.x as f32, p.y as f32, p.z as f32, w);
        dst.intensity = l.intensity.as_vec3().extend(0.0);
    }
    GpuFrame {
        proj: scene.camera.projection(width, height).as_mat4(),
        ambient: scene.ambient.as_vec3().extend(0.0),
        // The drawn target's size (gl_FragCoord's pixels), not the scene's: supersampling
        // draws into a larger target.
        screen: Vec4::new(width as f32, height as f32, sx as f32, sy as f32),
        counts: [scene.lights.len() as u32, 0, 0, 0],
        lights,
    }
}

pub fn objects(scene: &PreparedScene) -> Vec<GpuObject> {
    scene
        .objects
        .iter()
        .map(|o| {
            let mv: DMat4 = scene.view * o.transform;
            let nm = DMat4::from_mat3(DMat3::from_mat4(mv).inverse().transpose());
            let m = &o.material;
            GpuObject {
                model_view: mv.as_mat4(),
                normal_matrix: nm.as_mat4(),
                ka: m.ka.as_vec3().extend(0.0),
                kd: m.kd.as_vec3().extend(0.0),
                ks_shininess: m.ks.as_vec3().extend(m.shininess as f32),
            }
        })
        .collect()
}
