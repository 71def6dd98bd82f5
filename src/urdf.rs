//! The URDF importer: a robot description (XML, read by `roxmltree`) to the serial chain of
//! [`rafsmc_core::model::chain`], with every name, limit and friction value the file gives.
//!
//! What is read, and how (the choices where the URDF spec leaves room are ours, and the same as
//! Pinocchio's `buildModelFromUrdf` where it has one):
//! - joints `revolute`, `continuous` (a revolute joint without position limits: one coordinate),
//!   `prismatic`, `fixed`; `floating` and `planar` are refused (rafsmc controls fixed-base arms);
//! - the chain runs from the root link (the one link without a parent) to `tip`. By default `tip`
//!   is where the moving joints end when they form one chain; leaves hung below it by fixed
//!   joints (UR's `tool0`, `ee_link`) are lumped into it. When the moving joints branch (a
//!   gripper's two fingers) the tip must be given, and the error lists the candidates;
//! - every link off the chain (fingers, sensors, a second branch) is lumped rigidly into the link
//!   it hangs from, its joints at their zero positions; a `<mimic>` joint is fine there, refused
//!   on the chain; fixed joints merge their child into the parent exactly (masses, centres of
//!   mass and inertias combined by the parallel-axis theorem); links fixed to the root are part of
//!   the ground and carry no dynamics;
//! - `<origin xyz rpy>` on joints and inertials (missing: the identity); `<axis>` (missing:
//!   `1 0 0`, the URDF default; any direction, normalised); a missing `<inertial>` is a massless
//!   link; `<limit>` and `<dynamics damping friction>` are read (missing: unlimited, zero);
//! - unknown or namespaced elements and attributes (`<gazebo>`, `<transmission>`, `drake:…`) are
//!   ignored; meshes are never opened (`package://` URIs stay strings, the dynamics need only the
//!   inertials);
//! - the tool frame is the tip link's frame; a `tip` hung by fixed joints (UR's `tool0`) keeps the
//!   dynamics and makes that frame the tool's.
//!
//! Every error names the file, the line and column where there is one, and the link or joint.
use std::collections::HashMap;
use std::path::Path;

use rafsmc_core::model::chain::{JointConfig, JointKind, LinkInertial, Pose, MAX_JOINTS};

use crate::error::Error;
use crate::files;

/// Options of [`crate::arm::Arm::from_urdf_with`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UrdfOptions {
    /// The link where the chain ends (`None`: where the moving joints end, if they form one chain).
    pub tip: Option<String>,
    /// Reflected rotor inertia per moving joint `[kg·m² | kg]` (`None`: zero).
    pub armature: Option<Vec<f64>>,
    /// Gravity in the root link's frame `[m/s²]` (`None`: `[0, 0, −9.81]`).
    pub gravity: Option<[f64; 3]>,
}

/// Position, velocity and effort limits of a joint, as the URDF gives them (infinite where it
/// gives none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit `[rad | m]`.
    pub lower: f64,
    /// Upper position limit `[rad | m]`.
    pub upper: f64,
    /// Velocity limit `[rad/s | m/s]`.
    pub velocity: f64,
    /// Effort limit `[N·m | N]`.
    pub effort: f64,
}

/// One moving joint of the chain, with what the URDF says of it.
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// The joint's name.
    pub name: String,
    /// The URDF type: `revolute`, `continuous` or `prismatic`.
    pub urdf_type: String,
    /// Revolute (also `continuous`) or prismatic.
    pub kind: JointKind,
    /// The unit axis in the joint frame.
    pub axis: [f64; 3],
    /// Its limits.
    pub limits: JointLimits,
    /// Viscous damping `<dynamics damping>` `[N·m·s/rad | N·s/m]`.
    pub damping: f64,
    /// Coulomb friction `<dynamics friction>` `[N·m | N]`.
    pub friction: f64,
    /// The link it moves.
    pub child: String,
}

/// Where a URDF link sits: on body `body` (`None`: the fixed base) at `offset` in that body's
/// link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkInfo {
    /// The link's name.
    pub name: String,
    /// The chain body it is part of (`None`: the ground).
    pub body: Option<usize>,
    /// Its frame's pose in the body's link frame (the root's for the ground).
    pub offset: Pose,
}

/// A URDF reduced to a serial chain: what [`crate::arm::Arm`] is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfChain {
    /// The robot's name.
    pub robot: String,
    /// The root link.
    pub root: String,
    /// The tip link (the tool frame).
    pub tip: String,
    /// The chain's moving joints, root to tip.
    pub joints: Vec<JointInfo>,
    /// Every link of the file, in file order.
    pub links: Vec<LinkInfo>,
    /// The core's joint configurations (origins, axes, merged inertials, armature).
    pub config: Vec<JointConfig>,
    /// The tool frame in the last body's link frame.
    pub tool: Pose,
    /// Gravity `[m/s²]`.
    pub gravity: [f64; 3],
    /// Per body, the names of the links lumped into it (the body's own link first).
    pub body_links: Vec<Vec<String>>,
}

/// The XML parser's node limit: far above any arm's URDF (a Panda's has about 2 000 nodes).
const MAX_NODES: u32 = 1_000_000;

/// Reads a URDF file (at most [`files::MAX_TEXT_FILE_BYTES`]).
pub fn read_file(path: &Path, options: &UrdfOptions) -> Result<UrdfChain, Error> {
    let text = files::read_text(path, Some(files::MAX_TEXT_FILE_BYTES))?;
    parse(&text, &path.display().to_string(), options)
}

/// Reads URDF text; errors name `name` as the file.
pub fn parse(text: &str, name: &str, options: &UrdfOptions) -> Result<UrdfChain, Error> {
    Reader { text, name }.read(options)
}

struct Reader<'a> {
    text: &'a str,
    name: &'a str,
}

#[derive(Debug, Clone)]
struct RawLink {
    name: String,
    inertial: LinkInertial,
    at: usize,
}

#[derive(Debug, Clone)]
struct RawJoint {
    name: String,
    kind: String,
    parent: String,
    child: String,
    origin: Pose,
    axis: [f64; 3],
    axis_at: usize,
    limits: JointLimits,
    damping: f64,
    friction: f64,
    mimic: bool,
    at: usize,
}

type Node<'a, 'i> = roxmltree::Node<'a, 'i>;

fn elements<'a, 'i>(node: Node<'a, 'i>, tag: &'static str) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children()
        .filter(move |c| c.is_element() && c.tag_name().namespace().is_none() && c.tag_name().name() == tag)
}

fn element<'a, 'i>(node: Node<'a, 'i>, tag: &'static str) -> Option<Node<'a, 'i>> {
    elements(node, tag).next()
}

impl Reader<'_> {
    fn err_at(&self, pos: usize, message: String) -> Error {
        let (line, column) = line_column(self.text, pos);
        Error::Urdf { path: self.name.to_string(), line, column, message }
    }

    fn err(&self, message: String) -> Error {
        Error::Urdf { path: self.name.to_string(), line: 0, column: 0, message }
    }

    /// An attribute without a namespace, and where its value starts.
    fn attr<'n>(&self, node: Node<'n, '_>, name: &str) -> Option<(&'n str, usize)> {
        node.attributes()
            .find(|a| a.namespace().is_none() && a.name() == name)
            .map(|a| (a.value(), a.range_value().start))
    }

    fn required(&self, node: Node<'_, '_>, name: &str, what: &str) -> Result<String, Error> {
        match self.attr(node, name) {
            Some((v, _)) if !v.trim().is_empty() => Ok(v.to_string()),
            _ => Err(self.err_at(node.range().start, format!("{what} has no {name}"))),
        }
    }

    fn numbers<const K: usize>(&self, value: &str, at: usize, what: &str) -> Result<[f64; K], Error> {
        let mut out = [0.0; K];
        let mut n = 0;
        for word in value.split_ascii_whitespace() {
            if n == K {
                return Err(
                    self.err_at(at, format!("{what}: expected {K} numbers, found more in \"{value}\""))
                );
            }
            out[n] = match word.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                Ok(x) => return Err(self.err_at(at, format!("{what}: {x} is not a finite number"))),
                Err(_) => return Err(self.err_at(at, format!("{what}: \"{word}\" is not a number"))),
            };
            n += 1;
        }
        if n != K {
            return Err(self.err_at(at, format!("{what}: expected {K} numbers, found {n} in \"{value}\"")));
        }
        Ok(out)
    }

    fn number_or(&self, node: Node<'_, '_>, name: &str, default: f64, what: &str) -> Result<f64, Error> {
        match self.attr(node, name) {
            None => Ok(default),
            Some((v, at)) => Ok(self.numbers::<1>(v, at, &format!("{what} {name}"))?[0]),
        }
    }

    fn origin(&self, parent: Node<'_, '_>, what: &str) -> Result<Pose, Error> {
        let Some(o) = element(parent, "origin") else { return Ok(Pose::IDENTITY) };
        let xyz = match self.attr(o, "xyz") {
            Some((v, at)) => self.numbers::<3>(v, at, &format!("{what} origin xyz"))?,
            None => [0.0; 3],
        };
        let rpy = match self.attr(o, "rpy") {
            Some((v, at)) => self.numbers::<3>(v, at, &format!("{what} origin rpy"))?,
            None => [0.0; 3],
        };
        Ok(Pose::from_xyz_rpy(xyz, rpy))
    }

    fn link(&self, node: Node<'_, '_>) -> Result<RawLink, Error> {
        let name = self.required(node, "name", "a <link>")?;
        let what = format!("link \"{name}\"");
        let inertial = match element(node, "inertial") {
            None => LinkInertial::NONE,
            Some(inode) => {
                let pose = self.origin(inode, &format!("{what} inertial"))?;
                let mass_node = element(inode, "mass").ok_or_else(|| {
                    self.err_at(inode.range().start, format!("{what}: <inertial> has no <mass>"))
                })?;
                let (mv, mat) = self.attr(mass_node, "value").ok_or_else(|| {
                    self.err_at(mass_node.range().start, format!("{what}: <mass> has no value"))
                })?;
                let mass = self.numbers::<1>(mv, mat, &format!("{what} mass"))?[0];
                if mass < 0.0 {
                    return Err(self.err_at(mat, format!("{what}: mass {mass} is negative")));
                }
                let inode_i = element(inode, "inertia").ok_or_else(|| {
                    self.err_at(inode.range().start, format!("{what}: <inertial> has no <inertia>"))
                })?;
                let mut v = [0.0; 6];
                for (k, key) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"].iter().enumerate() {
                    v[k] = self.number_or(inode_i, key, 0.0, &format!("{what} inertia"))?;
                }
                let [ixx, ixy, ixz, iyy, iyz, izz] = v;
                let local = LinkInertial {
                    mass,
                    com: [0.0; 3],
                    inertia: [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]],
                };
                if let Err(reason) = local.check() {
                    return Err(self.err_at(
                        inode_i.range().start,
                        format!("{what}: inertia (ixx {ixx}, ixy {ixy}, ixz {ixz}, iyy {iyy}, iyz {iyz}, izz {izz}): {reason}"),
                    ));
                }
                // In the link frame: rotated by the inertial origin, centred at its xyz.
                LinkInertial::NONE.merged(&local, &pose)
            }
        };
        Ok(RawLink { name, inertial, at: node.range().start })
    }

    fn joint(&self, node: Node<'_, '_>) -> Result<RawJoint, Error> {
        let name = self.required(node, "name", "a <joint>")?;
        let what = format!("joint \"{name}\"");
        let kind = self.required(node, "type", &what)?;
        let link_of = |tag: &'static str| -> Result<String, Error> {
            let n = element(node, tag)
                .ok_or_else(|| self.err_at(node.range().start, format!("{what} has no <{tag}>")))?;
            self.required(n, "link", &format!("{what} <{tag}>"))
        };
        let parent = link_of("parent")?;
        let child = link_of("child")?;
        let origin = self.origin(node, &what)?;
        let (axis, axis_at) = match element(node, "axis").and_then(|a| self.attr(a, "xyz")) {
            Some((v, at)) => (self.numbers::<3>(v, at, &format!("{what} axis"))?, at),
            None => ([1.0, 0.0, 0.0], node.range().start),
        };
        let inf = f64::INFINITY;
        let mut limits = JointLimits { lower: -inf, upper: inf, velocity: inf, effort: inf };
        if let Some(l) = element(node, "limit") {
            if kind != "continuous" {
                limits.lower = self.number_or(l, "lower", -inf, &format!("{what} limit"))?;
                limits.upper = self.number_or(l, "upper", inf, &format!("{what} limit"))?;
                // URDF's defaults when <limit> is there without them: 0 (Pinocchio too).
                if self.attr(l, "lower").is_none() && self.attr(l, "upper").is_some() {
                    limits.lower = 0.0;
                }
            }
            limits.velocity = self.number_or(l, "velocity", inf, &format!("{what} limit"))?;
            limits.effort = self.number_or(l, "effort", inf, &format!("{what} limit"))?;
        }
        let (mut damping, mut friction) = (0.0, 0.0);
        if let Some(d) = element(node, "dynamics") {
            damping = self.number_or(d, "damping", 0.0, &format!("{what} dynamics"))?;
            friction = self.number_or(d, "friction", 0.0, &format!("{what} dynamics"))?;
        }
        let mimic = element(node, "mimic").is_some();
        Ok(RawJoint {
            name,
            kind,
            parent,
            child,
            origin,
            axis,
            axis_at,
            limits,
            damping,
            friction,
            mimic,
            at: node.range().start,
        })
    }

    fn read(&self, options: &UrdfOptions) -> Result<UrdfChain, Error> {
        let xacro = |at: usize| {
            self.err_at(
                at,
                "this is xacro text, not URDF: expand it first (`xacro robot.urdf.xacro > robot.urdf`)"
                    .into(),
            )
        };
        let opts = roxmltree::ParsingOptions { allow_dtd: false, nodes_limit: MAX_NODES };
        let doc = match roxmltree::Document::parse_with_options(self.text, opts) {
            Ok(doc) => doc,
            // `<xacro:…>` without its namespace declared does not parse as XML: say what it is.
            Err(_) if self.text.contains("<xacro:") => {
                return Err(xacro(self.text.find("<xacro:").unwrap_or(0)))
            }
            Err(e) => {
                let p = e.pos();
                return Err(Error::Urdf {
                    path: self.name.to_string(),
                    line: p.row,
                    column: p.col,
                    message: format!("malformed XML: {e}"),
                });
            }
        };
        // Expanded URDFs often keep `xmlns:xacro`; xacro *text* has xacro elements or `${…}`.
        for node in doc.descendants().filter(|n| n.is_element()) {
            let in_xacro = node.tag_name().namespace().is_some_and(|ns| ns.contains("xacro"));
            if in_xacro || node.attributes().any(|a| a.value().contains("${") || a.value().contains("$(")) {
                return Err(xacro(node.range().start));
            }
        }
        let robot = doc.root_element();
        if robot.tag_name().name() != "robot" {
            return Err(self.err_at(
                robot.range().start,
                format!("the root element is <{}>, not <robot>", robot.tag_name().name()),
            ));
        }
        let robot_name = self.required(robot, "name", "<robot>")?;

        let mut links: Vec<RawLink> = Vec::new();
        let mut link_index: HashMap<String, usize> = HashMap::new();
        for node in elements(robot, "link") {
            let l = self.link(node)?;
            if link_index.insert(l.name.clone(), links.len()).is_some() {
                return Err(self.err_at(l.at, format!("link \"{}\" is defined twice", l.name)));
            }
            links.push(l);
        }
        if links.is_empty() {
            return Err(self.err_at(robot.range().start, format!("robot \"{robot_name}\" has no <link>")));
        }
        let mut joints: Vec<RawJoint> = Vec::new();
        let mut parent_of: Vec<Option<usize>> = vec![None; links.len()]; // link → joint
        let mut seen_joint: HashMap<String, ()> = HashMap::new();
        for node in elements(robot, "joint") {
            let j = self.joint(node)?;
            if seen_joint.insert(j.name.clone(), ()).is_some() {
                return Err(self.err_at(j.at, format!("joint \"{}\" is defined twice", j.name)));
            }
            match j.kind.as_str() {
                "revolute" | "continuous" | "prismatic" | "fixed" => {}
                "floating" | "planar" => {
                    return Err(self.err_at(
                        j.at,
                        format!(
                            "joint \"{}\" is {}: rafsmc models fixed-base arms (revolute, continuous, prismatic and fixed joints)",
                            j.name, j.kind
                        ),
                    ))
                }
                other => {
                    return Err(self.err_at(
                        j.at,
                        format!(
                            "joint \"{}\" has type \"{other}\": expected one of revolute, continuous, prismatic, fixed",
                            j.name
                        ),
                    ))
                }
            }
            let Some(&p) = link_index.get(&j.parent) else {
                return Err(self.err_at(
                    j.at,
                    format!("joint \"{}\": parent link \"{}\" does not exist", j.name, j.parent),
                ));
            };
            let Some(&c) = link_index.get(&j.child) else {
                return Err(self.err_at(
                    j.at,
                    format!("joint \"{}\": child link \"{}\" does not exist", j.name, j.child),
                ));
            };
            if p == c {
                return Err(
                    self.err_at(j.at, format!("joint \"{}\" joins link \"{}\" to itself", j.name, j.parent))
                );
            }
            if let Some(other) = parent_of[c] {
                return Err(self.err_at(
                    j.at,
                    format!(
                        "link \"{}\" has two parents: joints \"{}\" and \"{}\"",
                        j.child, joints[other].name, j.name
                    ),
                ));
            }
            // Parsed numbers are finite, so the squared length is a number.
            if j.kind != "fixed" && j.axis.iter().map(|x| x * x).sum::<f64>() <= 0.0 {
                return Err(self
                    .err_at(j.axis_at, format!("joint \"{}\": axis {:?} has zero length", j.name, j.axis)));
            }
            parent_of[c] = Some(joints.len());
            joints.push(j);
        }
        let roots: Vec<usize> = (0..links.len()).filter(|&l| parent_of[l].is_none()).collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => {
                return Err(
                    self.err("the joints form a cycle: every link has a parent, so there is no root".into())
                )
            }
            many => {
                // More than one root: either a cycle detached from the root, or disconnected links.
                let names: Vec<&str> = many.iter().map(|&l| links[l].name.as_str()).collect();
                return Err(self.err(format!(
                    "the links do not form one tree: {} links have no parent ({})",
                    many.len(),
                    names.join(", ")
                )));
            }
        };
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()]; // link → joints
        for (k, j) in joints.iter().enumerate() {
            children[link_index[&j.parent]].push(k);
        }
        // Depth-first from the root (iterative): every link reached once, else a cycle.
        let mut order = Vec::with_capacity(links.len());
        let mut stack = vec![root];
        let mut reached = vec![false; links.len()];
        while let Some(l) = stack.pop() {
            reached[l] = true;
            order.push(l);
            for &k in children[l].iter().rev() {
                stack.push(link_index[&joints[k].child]);
            }
        }
        if let Some(l) = reached.iter().position(|r| !r) {
            return Err(self.err_at(
                links[l].at,
                format!(
                    "link \"{}\" is on a cycle of joints, not below the root \"{}\"",
                    links[l].name, links[root].name
                ),
            ));
        }
        let moving = |k: usize| joints[k].kind != "fixed";
        // The path root → link, as joints.
        let path_to = |mut l: usize| {
            let mut path = Vec::new();
            while let Some(k) = parent_of[l] {
                path.push(k);
                l = link_index[&joints[k].parent];
            }
            path.reverse();
            path
        };
        let tip = match &options.tip {
            Some(t) => match link_index.get(t) {
                Some(&l) => l,
                None => {
                    let names: Vec<&str> = links.iter().map(|l| l.name.as_str()).collect();
                    return Err(self.err(format!(
                        "tip \"{t}\" is not a link of robot \"{robot_name}\"; links: {}",
                        names.join(", ")
                    )));
                }
            },
            None => {
                // The links moved by a moving joint with no moving joint below them.
                let mut below_moving = vec![false; links.len()];
                for &l in order.iter().rev() {
                    for &k in &children[l] {
                        let c = link_index[&joints[k].child];
                        if moving(k) || below_moving[c] {
                            below_moving[l] = true;
                        }
                    }
                }
                let ends: Vec<usize> = (0..joints.len())
                    .filter(|&k| moving(k))
                    .map(|k| link_index[&joints[k].child])
                    .filter(|&c| !below_moving[c])
                    .collect();
                match ends.as_slice() {
                    [] => return Err(self.err(format!("robot \"{robot_name}\" has no moving joint"))),
                    [e] => *e,
                    many => {
                        let names: Vec<&str> = many.iter().map(|&l| links[l].name.as_str()).collect();
                        return Err(self.err(format!(
                            "the moving joints of robot \"{robot_name}\" do not form one chain: they end at {}; choose the tip (tip=, --tip): one of these, or a link above where they branch",
                            names.join(", ")
                        )));
                    }
                }
            }
        };
        if tip == root {
            return Err(
                self.err(format!("tip \"{}\" is the root link: the chain has no joint", links[tip].name))
            );
        }
        let path = path_to(tip);
        let chain_joints: Vec<usize> = path.iter().copied().filter(|&k| moving(k)).collect();
        if chain_joints.is_empty() {
            return Err(self.err(format!(
                "no moving joint between the root \"{}\" and the tip \"{}\"",
                links[root].name, links[tip].name
            )));
        }
        if chain_joints.len() > MAX_JOINTS {
            return Err(self.err(format!(
                "the chain from \"{}\" to \"{}\" has {} moving joints: at most {MAX_JOINTS} are supported",
                links[root].name,
                links[tip].name,
                chain_joints.len()
            )));
        }
        for &k in &chain_joints {
            if joints[k].mimic {
                return Err(self.err_at(
                    joints[k].at,
                    format!("joint \"{}\" on the chain is a <mimic> joint: rafsmc gives every chain joint its own coordinate", joints[k].name),
                ));
            }
        }
        // Bodies: each chain joint's child starts one; every other link joins its parent's body
        // at its joints' zero positions.
        let mut body_of_joint: HashMap<usize, usize> = HashMap::new();
        for (b, &k) in chain_joints.iter().enumerate() {
            body_of_joint.insert(k, b);
        }
        let mut place: Vec<(Option<usize>, Pose)> = vec![(None, Pose::IDENTITY); links.len()];
        for &l in &order {
            if let Some(k) = parent_of[l] {
                let p = link_index[&joints[k].parent];
                place[l] = match body_of_joint.get(&k) {
                    Some(&b) => (Some(b), Pose::IDENTITY),
                    None => (place[p].0, place[p].1.compose(&joints[k].origin)),
                };
            }
        }
        let n = chain_joints.len();
        let mut inertial = vec![LinkInertial::NONE; n];
        let mut body_links: Vec<Vec<String>> = vec![Vec::new(); n];
        for &l in &order {
            if let (Some(b), pose) = &place[l] {
                inertial[*b] = inertial[*b].merged(&links[l].inertial, pose);
                body_links[*b].push(links[l].name.clone());
            }
        }
        let armature = match &options.armature {
            None => vec![0.0; n],
            Some(a) if a.len() == n => a.clone(),
            Some(a) => {
                return Err(Error::Core(rafsmc_core::Error::SizeMismatch {
                    field: "armature",
                    expected: n,
                    found: a.len(),
                }))
            }
        };
        if let Some((i, &a)) = armature.iter().enumerate().find(|(_, a)| !(a.is_finite() && **a >= 0.0)) {
            return Err(Error::Core(rafsmc_core::Error::invalid_at(
                "armature",
                i,
                a,
                "must be finite and >= 0",
            )));
        }
        let gravity = options.gravity.unwrap_or([0.0, 0.0, -9.81]);
        if let Some((i, &g)) = gravity.iter().enumerate().find(|(_, g)| !g.is_finite()) {
            return Err(Error::Core(rafsmc_core::Error::invalid_at("gravity", i, g, "must be finite")));
        }
        let mut config = Vec::with_capacity(n);
        let mut infos = Vec::with_capacity(n);
        for (b, &k) in chain_joints.iter().enumerate() {
            let j = &joints[k];
            let p = link_index[&j.parent];
            let norm = j.axis.iter().map(|x| x * x).sum::<f64>().sqrt();
            let axis = if norm == 1.0 { j.axis } else { j.axis.map(|x| x / norm) };
            let kind = if j.kind == "prismatic" { JointKind::Prismatic } else { JointKind::Revolute };
            config.push(JointConfig {
                kind,
                axis,
                origin: place[p].1.compose(&j.origin),
                inertial: inertial[b],
                armature: armature[b],
            });
            infos.push(JointInfo {
                name: j.name.clone(),
                urdf_type: j.kind.clone(),
                kind,
                axis,
                limits: j.limits,
                damping: j.damping,
                friction: j.friction,
                child: j.child.clone(),
            });
        }
        let link_infos = order_by_file(&links, &place);
        Ok(UrdfChain {
            robot: robot_name,
            root: links[root].name.clone(),
            tip: links[tip].name.clone(),
            joints: infos,
            links: link_infos,
            config,
            tool: place[tip].1,
            gravity,
            body_links,
        })
    }
}

fn order_by_file(links: &[RawLink], place: &[(Option<usize>, Pose)]) -> Vec<LinkInfo> {
    links
        .iter()
        .zip(place)
        .map(|(l, (body, offset))| LinkInfo { name: l.name.clone(), body: *body, offset: *offset })
        .collect()
}

/// 1-based line and column (in characters) of byte `pos` of `text`.
fn line_column(text: &str, pos: usize) -> (u32, u32) {
    let pos = pos.min(text.len());
    let before = text.get(..pos).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |s| s.chars().count()) + 1;
    (line as u32, col as u32)
}
