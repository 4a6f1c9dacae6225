//! Rasterising a [`World`] into an occupancy [`Grid`] ([`Grid::rasterise`]: the lattice
//! it puts on the world, the shapes and the voxel map grown by the inflation) and the
//! per-node threat density ([`Grid::threat_density`]). These are `Grid` methods kept
//! above the world: the world holds a grid (its voxel map), so the grid module stays
//! below it.

use crate::error::{check_finite, check_positive, Error, Result};
use crate::geom::P3;
use crate::grid::Grid;
use crate::termination::{Limits, Stop};
use crate::world::World;

impl Grid {
    /// Rasterises `world` on the lattice of its bounds and resolution: nodes at
    /// `bounds.min + i * resolution` for `i = 0 ..= floor(extent / resolution)` per axis.
    /// A node is blocked when the world's signed clearance there is below `inflation`:
    /// analytic shapes are tested only on the nodes of their bounding box grown by the
    /// inflation; a voxel map (`world.map`) contributes its blocked cells grown by the
    /// inflation through its distance field (cell-box model; exact where the lattices
    /// coincide, interpolated elsewhere), and the nodes outside the map are blocked.
    ///
    /// ```
    /// use skyroute_core::grid::Grid;
    /// use skyroute_core::shapes::Shape;
    /// use skyroute_core::world::World;
    /// let mut w = World::empty(2, [[0.0, 10.0], [0.0, 10.0], [0.0, 0.0]], 1.0);
    /// w.obstacles.push(Shape::Circle { center: [5.0, 5.0, 0.0], radius: 2.0 });
    /// let g = Grid::rasterise(&w, 1.0).unwrap();
    /// assert_eq!(g.size, [11, 11, 1]);
    /// assert!(g.blocked[g.index([7, 5, 0])]);   // clearance 0 < 1
    /// assert!(!g.blocked[g.index([8, 5, 0])]);  // clearance 1, not below the inflation
    /// ```
    pub fn rasterise(world: &World, inflation: f64) -> Result<Grid> {
        Self::rasterise_within(world, inflation, &Limits::default()).map_err(Stop::into_error)
    }

    /// The lattice [`Grid::rasterise`] puts on `world`: nodes per axis and origin, the
    /// node count checked (at most 2e9, no overflow).
    pub fn lattice(world: &World) -> Result<([usize; 3], P3)> {
        let dim = world.dim;
        if dim != 2 && dim != 3 {
            return Err(Error::invalid("world.dim", dim, "must be 2 or 3"));
        }
        let res = check_positive("world.resolution", world.resolution)?;
        let mut size = [1usize; 3];
        let mut origin = [0.0; 3];
        let mut cells = 1.0f64;
        for k in 0..dim {
            let [lo, hi] = world.bounds[k];
            let ext = hi - lo;
            if !(ext.is_finite() && ext >= 0.0 && lo.is_finite()) {
                return Err(Error::invalid(
                    format!("world.bounds[{k}]"),
                    world.bounds[k],
                    "must be a finite [min, max]",
                ));
            }
            let n = (ext / res + 1e-9).floor() + 1.0;
            cells *= n;
            if cells.is_nan() || cells > 2.0e9 {
                return Err(Error::invalid(
                    "world.resolution",
                    res,
                    format!("gives more than 2e9 grid cells ({cells:.3e} on the first {} axes)", k + 1),
                ));
            }
            size[k] = n as usize;
            origin[k] = lo;
        }
        Ok((size, origin))
    }

    /// As [`Grid::rasterise`], within `limits`: the grid's memory is compared with the
    /// budget before it is allocated ([`Error::Memory`] naming `world.resolution`), and
    /// the deadline is checked while the shapes and the map are rasterised.
    pub fn rasterise_within(world: &World, inflation: f64, limits: &Limits) -> Result<Grid, Stop> {
        check_finite("inflation", inflation)?;
        if inflation < 0.0 {
            return Err(Error::invalid("inflation", inflation, "must be >= 0").into());
        }
        let dim = world.dim;
        let (size, origin) = Self::lattice(world)?;
        let res = world.resolution;
        let mut g = Grid::with_budget(dim, size, origin, res, &limits.memory, "world.resolution")?;
        let deadline = limits.deadline;
        deadline.check("rasterising the world")?;
        for i in world.distinct_obstacles_until(&deadline)? {
            g.block_shape_until(&world.obstacles[i], inflation, &deadline, |_| {})?;
        }
        if let Some(m) = &world.map {
            let f = m.distance_field_within(limits)?;
            let mut ticker = deadline.ticker(4096);
            for i in 0..g.len() {
                ticker.tick("rasterising the map")?;
                if g.blocked[i] {
                    continue;
                }
                let p = g.point(g.coord(i));
                let blocked = match m.node_of(p) {
                    None => true,
                    Some(c) => {
                        let q = m.point(c);
                        let on_node = (0..dim).all(|k| (p[k] - q[k]).abs() <= 1e-9 * m.resolution);
                        let d = if on_node { f.at(c) } else { f.sample(p).0 };
                        m.blocked[m.index(c)] || d < inflation
                    }
                };
                g.blocked[i] = blocked;
            }
        }
        Ok(g)
    }

    /// The summed threat density ([`World::threat_density`], masking included) at every
    /// node, in index order; each threat touches only the nodes of its bounding box.
    pub fn threat_density(&self, world: &World) -> Vec<f64> {
        let mut out = vec![0.0; self.len()];
        for t in &world.threats {
            let Some((a, b)) = self.node_box(t.center, t.radius) else { continue };
            for z in a[2]..=b[2] {
                for y in a[1]..=b[1] {
                    for x in a[0]..=b[0] {
                        let c = [x, y, z];
                        out[self.index(c)] += world.seen_density(t, self.point(c));
                    }
                }
            }
        }
        out
    }
}
