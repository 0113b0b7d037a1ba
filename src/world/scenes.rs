//! Generated tabletop scenes: 3 to 6 objects of random categories and colours in front of
//! the robot, with the arms at the side and the head looking at the table.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Category, Color, Scene, SceneObject, Table};

/// A typical size for a category (m).
pub fn typical_size(c: Category) -> [f64; 3] {
    match c {
        Category::Plate => [0.18, 0.18, 0.025],
        Category::Banana => [0.18, 0.06, 0.04],
        Category::Bottle => [0.07, 0.07, 0.22],
        Category::Bowl => [0.15, 0.15, 0.07],
        Category::Box => [0.14, 0.12, 0.09],
        Category::Mug => [0.11, 0.08, 0.1],
        Category::Cup => [0.08, 0.08, 0.1],
        Category::Can => [0.07, 0.07, 0.12],
        Category::Ball => [0.07, 0.07, 0.07],
        Category::Block => [0.06, 0.06, 0.06],
    }
}

/// The categories the generated scenes draw their graspable objects from (no plates, no
/// containers).
const GRASPABLE: [Category; 7] = [
    Category::Mug,
    Category::Cup,
    Category::Ball,
    Category::Banana,
    Category::Bottle,
    Category::Can,
    Category::Block,
];

/// The contract's table with nothing on it, the robot in its typical state.
fn empty_scene() -> Scene {
    Scene {
        table: Table {
            size: [0.9, 1.4, 0.04],
            xyz: [0.95, 0.0, 0.70],
        },
        objects: vec![],
        state: typical_state(),
    }
}

/// The contract's typical state: torso 0.2, head tilted at the table, arms at the side.
pub fn typical_state() -> std::collections::BTreeMap<String, f64> {
    [
        ("torso_lift_joint", 0.2),
        ("head_tilt_joint", 0.75),
        ("r_shoulder_pan_joint", -2.0),
        ("r_shoulder_lift_joint", 1.1),
        ("r_upper_arm_roll_joint", -1.6),
        ("r_elbow_flex_joint", -1.9),
        ("r_wrist_flex_joint", -0.5),
        ("l_shoulder_pan_joint", 2.0),
        ("l_shoulder_lift_joint", 1.1),
        ("l_upper_arm_roll_joint", 1.6),
        ("l_elbow_flex_joint", -1.9),
        ("l_wrist_flex_joint", -0.5),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v))
    .collect()
}

/// Makes `o` the large held box of the placement evaluations and the relation network's
/// data: a box of 12 to 24 cm by 12 to 24 cm, 6 to 15 cm tall (drawn from `rng` in that
/// order), moved off the table (it is in the hand, so where it stood does not matter).
///
/// # Examples
/// ```
/// use pickplace::world::{Category, scenes::{as_large_held_box, random_scene}};
/// use rand::SeedableRng;
/// let mut scene = random_scene(1, 0.03);
/// as_large_held_box(&mut scene.objects[0], &mut rand_chacha::ChaCha8Rng::seed_from_u64(1));
/// assert_eq!(scene.objects[0].category, Category::Box);
/// assert!((0.12..0.24).contains(&scene.objects[0].size[0]));
/// ```
pub fn as_large_held_box<R: Rng>(o: &mut SceneObject, rng: &mut R) {
    o.category = Category::Box;
    o.size = [
        rng.random_range(0.12..0.24),
        rng.random_range(0.12..0.24),
        rng.random_range(0.06..0.15),
    ];
    o.xyz = [2.0, 2.0, 0.0];
}

/// Scene `seed`: 3 to 6 objects on the table, at least `gap` metres apart (between their
/// bounding circles), sizes varied by up to 20%.
///
/// # Examples
/// ```
/// let s = pickplace::world::scenes::random_scene(7, 0.03);
/// assert!((3..=6).contains(&s.objects.len()));
/// assert!(s.validate().is_ok());
/// ```
pub fn random_scene(seed: u64, gap: f64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let table = Table {
        size: [0.9, 1.4, 0.04],
        xyz: [0.95, 0.0, 0.70],
    };
    let mut scene = Scene {
        table,
        objects: vec![],
        state: typical_state(),
    };
    let n = rng.random_range(3..=6);
    let mut tries = 0;
    while scene.objects.len() < n && tries < 1000 {
        tries += 1;
        let c = Category::ALL[rng.random_range(0..Category::ALL.len())];
        let k = rng.random_range(0.8..1.2);
        try_add(&mut scene, c, k, (0.62..1.05, -0.4..0.4), gap, &mut rng);
    }
    scene
}

/// The two containers of a tidy scene ([`tidy_scene`]) as (left, right) object indices:
/// left has the larger y. `None` unless the scene has exactly two.
///
/// # Examples
/// ```
/// use pickplace::world::scenes::{tidy_boxes, tidy_scene};
/// let s = tidy_scene(5, 0.04);
/// let (l, r) = tidy_boxes(&s).unwrap();
/// assert!(s.objects[l].xyz[1] > s.objects[r].xyz[1]);
/// ```
pub fn tidy_boxes(scene: &Scene) -> Option<(usize, usize)> {
    let boxes: Vec<usize> = (0..scene.objects.len())
        .filter(|&i| scene.objects[i].category.is_container())
        .collect();
    let [a, b] = boxes[..] else { return None };
    Some(if scene.objects[a].xyz[1] > scene.objects[b].xyz[1] {
        (a, b)
    } else {
        (b, a)
    })
}

/// A scene for the main job's evaluation, like the paper's robot table: 3 to 5 objects
/// within the right arm's reach (x 0.55 to 0.82 m, y -0.45 to 0.25 m), one or two of them
/// containers, at least `gap` apart. Plates are left out (a flat disc cannot be grasped by
/// a parallel gripper from above).
///
/// # Examples
/// ```
/// let s = pickplace::world::scenes::reachable_scene(3, 0.04);
/// assert!(s.validate().is_ok() && s.objects.len() >= 3);
/// ```
pub fn reachable_scene(seed: u64, gap: f64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut scene = empty_scene();
    let n = rng.random_range(3..=5);
    let containers = rng.random_range(1..=2);
    let mut tries = 0;
    while scene.objects.len() < n && tries < 2000 {
        tries += 1;
        let c = if scene.objects.len() < containers {
            [Category::Bowl, Category::Box][rng.random_range(0..2)]
        } else {
            GRASPABLE[rng.random_range(0..GRASPABLE.len())]
        };
        let k = rng.random_range(0.85..1.15);
        try_add(&mut scene, c, k, (0.55..0.82, -0.45..0.25), gap, &mut rng);
    }
    scene
}

/// The tidy-up experiment's scene (the paper's second experiment): two boxes large enough
/// for two or three objects each, one on the left (centre y 0.16 to 0.26 m) and one on the
/// right (y -0.46 to -0.36 m), and four graspable
/// objects of random colours between them, all within the right arm's reach and at least
/// `gap` apart.
///
/// # Examples
/// ```
/// use pickplace::world::Category;
/// let s = pickplace::world::scenes::tidy_scene(5, 0.04);
/// assert!(s.validate().is_ok());
/// assert_eq!(s.objects.iter().filter(|o| o.category == Category::Box).count(), 2);
/// assert_eq!(s.objects.len(), 6);
/// ```
pub fn tidy_scene(seed: u64, gap: f64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut scene = empty_scene();
    for (area, tries) in [
        ((0.62..0.74, 0.16..0.26), 200),
        ((0.62..0.74, -0.46..-0.36), 200),
    ] {
        let n = scene.objects.len();
        for _ in 0..tries {
            if scene.objects.len() > n {
                break;
            }
            // Bins that hold two or three objects (21 to 24 cm by 18 to 20 cm).
            let k = rng.random_range(1.5..1.7);
            try_add(&mut scene, Category::Box, k, area.clone(), gap, &mut rng);
        }
    }
    let mut tries = 0;
    while scene.objects.len() < 6 && tries < 4000 {
        tries += 1;
        let c = GRASPABLE[rng.random_range(0..GRASPABLE.len())];
        let k = rng.random_range(0.85..1.1);
        try_add(&mut scene, c, k, (0.52..0.84, -0.28..0.08), gap, &mut rng);
    }
    scene
}

/// A scene with one object of category `c` on the table in front of the robot, its
/// size (0.85 to 1.15 times typical), colour, position and yaw drawn from `seed`: the
/// grasping evaluation's and benchmark's scenes.
///
/// # Examples
/// ```
/// use pickplace::world::Category;
/// use pickplace::world::scenes::single_object_scene;
/// let s = single_object_scene(Category::Mug, 7);
/// assert_eq!(s.objects.len(), 1);
/// assert!(s.validate().is_ok());
/// assert_eq!(s, single_object_scene(Category::Mug, 7));
/// ```
pub fn single_object_scene(c: Category, seed: u64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let k = rng.random_range(0.85..1.15);
    let s = typical_size(c).map(|v| v * k);
    Scene {
        table: Table {
            size: [0.9, 1.4, 0.04],
            xyz: [0.95, 0.0, 0.70],
        },
        objects: vec![SceneObject {
            id: c.name().into(),
            category: c,
            color: Color::ALL[rng.random_range(0..Color::ALL.len())],
            size: s,
            xyz: [
                rng.random_range(0.6..0.85),
                rng.random_range(-0.35..0.2),
                0.72 + s[2] / 2.0,
            ],
            yaw: rng.random_range(-1.5..1.5),
        }],
        state: typical_state(),
    }
}

/// Adds an object of category `c` scaled by `k` at a random place and yaw in `area`
/// (x range, y range) when it stays `gap` clear of the others and the scene stays valid.
fn try_add(
    scene: &mut Scene,
    c: Category,
    k: f64,
    area: (std::ops::Range<f64>, std::ops::Range<f64>),
    gap: f64,
    rng: &mut ChaCha8Rng,
) {
    let s = typical_size(c).map(|v| v * k);
    let o = SceneObject {
        id: format!("{}{}", c.name(), scene.objects.len() + 1),
        category: c,
        color: Color::ALL[rng.random_range(0..Color::ALL.len())],
        size: s,
        xyz: [
            rng.random_range(area.0),
            rng.random_range(area.1),
            0.72 + s[2] / 2.0,
        ],
        yaw: rng.random_range(-1.5..1.5),
    };
    let r = |o: &SceneObject| 0.5 * (o.size[0] * o.size[0] + o.size[1] * o.size[1]).sqrt();
    let spaced = scene.objects.iter().all(|p| {
        let d = ((p.xyz[0] - o.xyz[0]).powi(2) + (p.xyz[1] - o.xyz[1]).powi(2)).sqrt();
        d > r(p) + r(&o) + gap
    });
    if spaced {
        scene.objects.push(o);
        if scene.validate().is_err() {
            scene.objects.pop();
        }
    }
}
