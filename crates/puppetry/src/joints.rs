//! The link between a puppet and its joint entities: found by name ([`find_joints`]), kept both ways
//! ([`PuppetJoints`] on the puppet, [`PuppetJointOf`] on each joint), and the pose written through it.
//!
//! Each joint entity knows its puppet and its index in the puppet's skeleton, as Bevy's `AnimatedBy` links an
//! animation target to its player: the joints' transforms are then written in one pass over the joints in
//! storage order, a puppet looked up once for its run of joints, instead of a lookup of each of the 31 joint
//! entities from its puppet.

use crate::convert::ToBevy;
use crate::{Puppet, PuppetMode};
use bevy::ecs::lifecycle::HookContext;
use bevy::ecs::world::DeferredWorld;
use bevy::prelude::*;
use puppetry_core::skeleton::{Pose, Skeleton};
use std::collections::HashMap;

/// The joint entities of a puppet, by skeleton joint index (`None`: a joint the character lacks, left still).
///
/// Inserting it (the plugin does, once a puppet's joints are found by name; a game may insert its own)
/// gives each named entity a [`PuppetJointOf`] link back to the puppet; replacing or removing it takes those
/// links away again.
#[derive(Component, Debug, Default, Clone, Reflect)]
#[reflect(Component, Default, Debug)]
#[component(on_insert = link_joints, on_discard = unlink_joints)]
pub struct PuppetJoints(pub Vec<Option<Entity>>);

impl PuppetJoints {
    /// Each bound joint: its skeleton index and entity.
    fn bound(&self) -> impl Iterator<Item = (usize, Entity)> + '_ {
        self.0
            .iter()
            .enumerate()
            .filter_map(|(i, e)| e.map(|e| (i, e)))
    }
}

/// On a joint entity: the puppet that drives it and the joint's index in that puppet's skeleton. Kept by the
/// plugin from each puppet's [`PuppetJoints`]; read it to know which puppet moves an entity. An entity named
/// by two puppets is driven by the one bound last (with a warning).
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Reflect)]
#[reflect(Component, Debug, PartialEq)]
pub struct PuppetJointOf {
    puppet: Entity,
    index: usize,
}

impl PuppetJointOf {
    /// The puppet that drives this joint.
    pub fn puppet(&self) -> Entity {
        self.puppet
    }

    /// The joint's index in the puppet's skeleton.
    pub fn index(&self) -> usize {
        self.index
    }
}

/// The links that `puppet`'s [`PuppetJoints`] give its joints (none without it).
fn links_of(world: &DeferredWorld, puppet: Entity) -> Vec<(Entity, PuppetJointOf)> {
    world
        .get::<PuppetJoints>(puppet)
        .map_or_else(Vec::new, |joints| {
            joints
                .bound()
                .map(|(index, e)| (e, PuppetJointOf { puppet, index }))
                .collect()
        })
}

fn link_joints(mut world: DeferredWorld, ctx: HookContext) {
    let puppet = ctx.entity;
    let links = links_of(&world, puppet);
    world.commands().queue(move |world: &mut World| {
        for (e, link) in links {
            let Ok(mut joint) = world.get_entity_mut(e) else {
                continue;
            };
            if let Some(old) = joint.get::<PuppetJointOf>()
                && old.puppet != puppet
            {
                warn!(
                    "entity {e} is a joint of puppet {} and of puppet {puppet}; {puppet} drives it now",
                    old.puppet
                );
            }
            joint.insert(link);
        }
    });
}

fn unlink_joints(mut world: DeferredWorld, ctx: HookContext) {
    let links = links_of(&world, ctx.entity);
    // Checked when applied: a link that another binding has replaced since is not this one's to take.
    world.commands().queue(move |world: &mut World| {
        for (e, link) in links {
            if let Ok(mut joint) = world.get_entity_mut(e)
                && joint.get::<PuppetJointOf>() == Some(&link)
            {
                joint.remove::<PuppetJointOf>();
            }
        }
    });
}

/// The entities of `skeleton`'s joints among `root` and its descendants, by `Name` (the first of a name), once
/// most of them are there (`None` before: a glTF scene spawns its nodes a few frames after its root). A joint
/// not found stays `None` and is left still. For a game's own playback of a clip on a character (see
/// [`write_pose`]).
pub fn find_joints(
    root: Entity,
    skeleton: &Skeleton,
    children: &Query<&Children>,
    names: &Query<&Name>,
) -> Option<PuppetJoints> {
    let mut by_name: HashMap<&str, Entity> = HashMap::new();
    for e in std::iter::once(root).chain(children.iter_descendants(root)) {
        if let Ok(n) = names.get(e) {
            by_name.entry(n.as_str()).or_insert(e);
        }
    }
    let joints: Vec<Option<Entity>> = skeleton
        .joints
        .iter()
        .map(|j| by_name.get(j.name.as_str()).copied())
        .collect();
    let found = joints.iter().filter(|j| j.is_some()).count();
    (found * 2 >= joints.len() && found > 0).then_some(PuppetJoints(joints))
}

/// Find each puppet's joints among its descendants by name (including the puppet itself).
pub(crate) fn bind_joints(
    mut commands: Commands,
    puppets: Query<(Entity, &Puppet), Without<PuppetJoints>>,
    children: Query<&Children>,
    names: Query<&Name>,
) {
    for (entity, puppet) in &puppets {
        if !puppet.clip_ready {
            continue;
        }
        if let Some(joints) = find_joints(entity, &puppet.clip.skeleton, &children, &names) {
            let missing = joints.0.iter().filter(|j| j.is_none()).count();
            if missing > 0 {
                warn!(
                    "puppet {entity}: {missing} of {} joints not found by name; they stay still",
                    joints.0.len()
                );
            }
            commands.entity(entity).insert(joints);
        }
    }
}

/// Joint `j` of a pose as a Bevy local translation and rotation (the file's parent frame taken back out;
/// clip units times `scale`); `None` for a joint the pose or skeleton lacks.
fn joint_local(pose: &Pose, skeleton: &Skeleton, j: usize, scale: f32) -> Option<(Vec3, Quat)> {
    let (r, t) = (pose.rotations.get(j)?, pose.translations.get(j)?);
    if j >= skeleton.len() {
        return None;
    }
    let (t, r) = skeleton.file_local(j, *t, *r);
    Some((t.to_bevy() * scale, r.to_bevy()))
}

/// Write a pose of a clip's skeleton to its joint entities' local transforms, clip units times `scale` (a glTF
/// skeleton's baked parent frame taken back out: the engine keeps the nodes above the root joint). What the
/// plugin does each frame; public for a game's own playback of a clip (a keyboard mode's walk).
pub fn write_pose(
    pose: &Pose,
    skeleton: &Skeleton,
    joints: &PuppetJoints,
    scale: f32,
    transforms: &mut Query<&mut Transform>,
) {
    for (j, e) in joints.bound() {
        if let Some((t, r)) = joint_local(pose, skeleton, j, scale)
            && let Ok(mut tf) = transforms.get_mut(e)
        {
            tf.rotation = r;
            tf.translation = t;
        }
    }
}

/// A controlled puppet as its joints' write reads it: the puppet, its latest pose, and the joints it names.
type Driver<'a> = (&'a Puppet, &'a Pose, &'a PuppetJoints);

/// Write each controlled puppet's pose to its joints' transforms, in one pass over the joints in storage
/// order: a puppet's joints are spawned together and lie side by side, so each puppet is looked up once for
/// its run of joints instead of every joint entity once from its puppet. A link its puppet no longer names
/// (rebound since) is skipped.
pub(crate) fn write_joint_transforms(
    puppets: Query<(&Puppet, &PuppetMode, &PuppetJoints)>,
    mut joints: Query<(Entity, &PuppetJointOf, &mut Transform)>,
) {
    // The puppet of the run of joints being written, and what it drives them with (`None`: not under control).
    let mut current: Option<(Entity, Option<Driver>)> = None;
    for (entity, link, mut tf) in &mut joints {
        let driver = match current {
            Some((p, driver)) if p == link.puppet => driver,
            _ => {
                let driver = match puppets.get(link.puppet) {
                    Ok((puppet, PuppetMode::Controlling(control), bound)) => {
                        Some((puppet, &control.output().pose, bound))
                    }
                    _ => None,
                };
                current = Some((link.puppet, driver));
                driver
            }
        };
        let Some((puppet, pose, bound)) = driver else {
            continue;
        };
        if bound.0.get(link.index) != Some(&Some(entity)) {
            continue;
        }
        if let Some((t, r)) =
            joint_local(pose, &puppet.clip.skeleton, link.index, puppet.joint_units)
        {
            tf.rotation = r;
            tf.translation = t;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(world: &World, e: Entity) -> Option<(Entity, usize)> {
        world
            .get::<PuppetJointOf>(e)
            .map(|l| (l.puppet(), l.index()))
    }

    #[test]
    fn joint_links_follow_their_puppets_bindings() {
        let mut world = World::new();
        let [p, q, a, b, c] = [(); 5].map(|_| world.spawn_empty().id());
        world
            .entity_mut(p)
            .insert(PuppetJoints(vec![Some(a), None, Some(b)]));
        world.flush();
        assert_eq!(link(&world, a), Some((p, 0)));
        assert_eq!(link(&world, b), Some((p, 2)));
        // A second puppet naming `b` takes it.
        world.entity_mut(q).insert(PuppetJoints(vec![Some(b)]));
        world.flush();
        assert_eq!(link(&world, b), Some((q, 0)));
        // Rebinding `p` drops its old links but not the one `q` holds now.
        world.entity_mut(p).insert(PuppetJoints(vec![Some(c)]));
        world.flush();
        assert_eq!(link(&world, a), None);
        assert_eq!(link(&world, b), Some((q, 0)));
        assert_eq!(link(&world, c), Some((p, 0)));
        world.entity_mut(q).remove::<PuppetJoints>();
        world.flush();
        assert_eq!(link(&world, b), None);
        world.despawn(p);
        world.flush();
        assert_eq!(link(&world, c), None);
        // A joint despawned before its puppet is unbound does no harm.
        world.entity_mut(q).insert(PuppetJoints(vec![Some(a)]));
        world.flush();
        world.despawn(a);
        world.entity_mut(q).remove::<PuppetJoints>();
        world.flush();
    }
}
