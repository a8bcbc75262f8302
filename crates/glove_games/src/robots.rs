//! The project's robot characters: a skeleton from `puppetry_core::tools::author` with a box for every bone.

use bevy::prelude::*;
use puppetry::ToBevy;
use puppetry_core::skeleton::Skeleton;

/// Spawn a robot: joints (via `puppetry::spawn_skeleton`, offsets times `scale`) with one box per bone, from each
/// joint to each child (or to its end site). Returns the joint entities in skeleton order (the root first).
pub fn spawn_robot(
    commands: &mut Commands,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<StandardMaterial>,
    skeleton: &Skeleton,
    scale: f32,
    colour: Color,
) -> Vec<Entity> {
    let ids = puppetry::spawn_skeleton_joints(commands, skeleton, scale);
    // The joints carry meshes, so they take part in visibility like any parent of a mesh.
    for &id in &ids {
        commands.entity(id).insert(Visibility::default());
    }
    let body = materials.add(StandardMaterial {
        base_color: colour,
        metallic: 0.3,
        perceptual_roughness: 0.5,
        ..Default::default()
    });
    let head = materials.add(StandardMaterial {
        base_color: Color::srgb(0.9, 0.9, 0.95),
        ..Default::default()
    });
    let children = skeleton.children();
    // A torso box on the root, spanning where its children attach (a quadruped's body, a biped's pelvis).
    if let Some(kids) = children.first().filter(|k| k.len() > 1) {
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for &c in kids {
            let o = skeleton.joints[c].offset;
            let v = o.to_bevy() * scale;
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let size = (hi - lo).max(Vec3::splat(0.08 * scale));
        commands.spawn((
            Mesh3d(meshes.add(Cuboid::new(size.x, size.y.min(0.25 * scale), size.z))),
            MeshMaterial3d(body.clone()),
            Transform::from_translation((lo + hi) * 0.5),
            ChildOf(ids[0]),
        ));
    }
    for (i, j) in skeleton.joints.iter().enumerate() {
        let mut ends: Vec<[f64; 3]> = children[i]
            .iter()
            .map(|&c| skeleton.joints[c].offset)
            .collect();
        if let Some(e) = j.end_site {
            ends.push(e);
        }
        for end in ends {
            let v = end.to_bevy() * scale;
            let len = v.length();
            if len < 1e-4 {
                continue;
            }
            let thick = (0.09 * scale).min(len * 0.6).max(0.02 * scale);
            let is_head = j.name.contains("Head");
            let mesh = meshes.add(Cuboid::new(thick, len, thick));
            let material = if is_head { head.clone() } else { body.clone() };
            commands.spawn((
                Mesh3d(mesh),
                MeshMaterial3d(material),
                Transform::from_translation(v * 0.5)
                    .with_rotation(Quat::from_rotation_arc(Vec3::Y, v / len)),
                ChildOf(ids[i]),
            ));
        }
    }
    ids
}
