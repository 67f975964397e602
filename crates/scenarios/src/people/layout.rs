//! The geometry of the people-finding problem, all precomputed sparsely:
//! the person's cells, the robot's poses and moves, line of sight within
//! the sensor's range per pose, and travel distances between poses.

use std::collections::VecDeque;

use crate::ScenarioError;
use crate::maps::{OccupancyMap, resample};
use crate::nav::AXES;

use super::PeopleConfig;

/// Marks "no such cell" in the per-map-cell numbering.
const NONE: u32 = u32::MAX;

/// One robot pose: a free cell of the navigation grid, standing on a person cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RobotNode {
    /// Its cell (x, y) on the navigation grid.
    pub coarse: (usize, usize),
    /// The person cell it stands on (a hidden-state index).
    pub cell: usize,
}

/// Everything about where the person can be and where the robot can go.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The map at the person's resolution.
    grid: OccupancyMap,
    /// Person cell i is `cells[i]` on `grid`.
    cells: Vec<(usize, usize)>,
    /// Per grid cell (`y · width + x`), its person-cell number or [`NONE`].
    number: Vec<u32>,
    nodes: Vec<RobotNode>,
    start: usize,
    /// `moves[node][action]`: the node reached (the same node when blocked).
    moves: Vec<[u32; 4]>,
    /// Per node, the person cells in view, sorted.
    visible: Vec<Vec<u32>>,
    /// Per person cell, the nodes that see it, sorted.
    seen_from: Vec<Vec<u32>>,
    /// Moves between nodes, `distances[u · n + v]` (`u16::MAX`: unreachable, never kept).
    distances: Vec<u16>,
    /// Per person cell, the node a heuristic drives to in order to see it.
    home: Vec<u32>,
}

impl Layout {
    /// Builds the layout of `map` under `config` (checked first).
    ///
    /// The person's cells are the free cells of the map at
    /// `config.person_cells`, 4-connected to the cell the robot starts on
    /// (free specks the person could never reach from there are left out).
    /// Robot poses are the free cells of the navigation grid that hold such
    /// a person cell and that the robot can reach from its start.
    ///
    /// # Errors
    /// [`ScenarioError::Config`] when the start is not on a robot pose, more
    /// than 65,535 poses, and the map's resampling errors.
    pub fn new(map: &OccupancyMap, config: &PeopleConfig) -> Result<Self, ScenarioError> {
        config.check()?;
        let grid = resample(map, &config.person_cells)?;
        let coarse = resample(map, &config.robot_cells)?;
        let k = (config.robot_cells.resolution / config.person_cells.resolution).round() as usize;
        let [sx, sy] = config.start;
        let (scx, scy) = coarse.cell_at(sx, sy).ok_or_else(|| {
            ScenarioError::Config(format!("start = [{sx}, {sy}] m lies outside the map"))
        })?;
        let start_fine = nearest_free_in_block(&grid, scx, scy, k, |_| true).ok_or_else(|| {
            ScenarioError::Config(format!(
                "start = [{sx}, {sy}] m: its {} m cell holds no free {} m cell",
                config.robot_cells.resolution, config.person_cells.resolution
            ))
        })?;
        let (cells, number) = component(&grid, start_fine);

        // Candidate nodes: every coarse free cell with a person cell in its block.
        let mut coarse_node = vec![NONE; coarse.n_cells()];
        let mut candidates = Vec::new();
        for cy in 0..coarse.height() {
            for cx in 0..coarse.width() {
                if !coarse.is_free(cx as i64, cy as i64) {
                    continue;
                }
                let inside = |(x, y): (usize, usize)| number[y * grid.width() + x] != NONE;
                if let Some((x, y)) = nearest_free_in_block(&grid, cx, cy, k, inside) {
                    coarse_node[cy * coarse.width() + cx] = candidates.len() as u32;
                    let cell = number[y * grid.width() + x] as usize;
                    candidates.push(RobotNode {
                        coarse: (cx, cy),
                        cell,
                    });
                }
            }
        }
        let start_candidate = coarse_node[scy * coarse.width() + scx];
        if start_candidate == NONE {
            return Err(ScenarioError::Config(format!(
                "start = [{sx}, {sy}] m is not on a free {} m cell of the map",
                config.robot_cells.resolution
            )));
        }
        let step = |c: &[RobotNode], u: usize, (dx, dy): (i64, i64)| -> Option<u32> {
            let (cx, cy) = c[u].coarse;
            let (nx, ny) = (cx as i64 + dx, cy as i64 + dy);
            let v = coarse.index(nx, ny).map(|i| coarse_node[i])?;
            (v != NONE && line_of_sight(&grid, cells[c[u].cell], cells[c[v as usize].cell]))
                .then_some(v)
        };
        // Keep the candidates the robot can reach from its start.
        let mut keep = vec![NONE; candidates.len()];
        let mut order = vec![start_candidate as usize];
        keep[start_candidate as usize] = 0;
        let mut head = 0;
        while head < order.len() {
            let u = order[head];
            head += 1;
            for axis in AXES {
                if let Some(v) = step(&candidates, u, axis)
                    && keep[v as usize] == NONE
                {
                    keep[v as usize] = order.len() as u32;
                    order.push(v as usize);
                }
            }
        }
        if order.len() > u16::MAX as usize {
            return Err(ScenarioError::Config(format!(
                "{} robot poses are too many (at most 65,535): use larger robot_cells",
                order.len()
            )));
        }
        // Number the kept nodes in grid order (row-major from the bottom).
        order.sort_unstable();
        keep.iter_mut().for_each(|k| *k = NONE);
        for (i, &c) in order.iter().enumerate() {
            keep[c] = i as u32;
        }
        let nodes: Vec<RobotNode> = order.iter().map(|&c| candidates[c]).collect();
        let moves: Vec<[u32; 4]> = order
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                AXES.map(|axis| step(&candidates, c, axis).map_or(i as u32, |v| keep[v as usize]))
            })
            .collect();
        let start = keep[start_candidate as usize] as usize;
        let visible: Vec<Vec<u32>> = nodes
            .iter()
            .map(|n| visible_cells(&grid, &cells, &number, cells[n.cell], config.sensor_range))
            .collect();
        let mut seen_from = vec![Vec::new(); cells.len()];
        for (u, list) in visible.iter().enumerate() {
            for &s in list {
                seen_from[s as usize].push(u as u32);
            }
        }
        let distances = all_distances(&moves);
        let mut layout = Self {
            grid,
            cells,
            number,
            nodes,
            start,
            moves,
            visible,
            seen_from,
            distances,
            home: Vec::new(),
        };
        layout.home = (0..layout.cells.len())
            .map(|s| layout.home_of(s) as u32)
            .collect();
        Ok(layout)
    }

    /// The map at the person's resolution.
    pub fn grid(&self) -> &OccupancyMap {
        &self.grid
    }

    /// Number of person cells.
    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }

    /// Person cell `s` as (x, y) on [`Layout::grid`].
    pub fn cell(&self, s: usize) -> (usize, usize) {
        self.cells[s]
    }

    /// The person cells, (x, y) per number.
    pub fn cells(&self) -> &[(usize, usize)] {
        &self.cells
    }

    /// The person-cell number of grid cell (x, y), if it is one.
    pub fn number_of(&self, x: usize, y: usize) -> Option<usize> {
        (x < self.grid.width())
            .then(|| self.number.get(y * self.grid.width() + x))
            .flatten()
            .filter(|&&n| n != NONE)
            .map(|&n| n as usize)
    }

    /// The robot poses.
    pub fn nodes(&self) -> &[RobotNode] {
        &self.nodes
    }

    /// The pose the robot starts at.
    pub fn start(&self) -> usize {
        self.start
    }

    /// The pose reached from `node` by `action` (E, N, W, S; blocked: stays).
    pub fn next(&self, node: usize, action: usize) -> usize {
        self.moves[node][action] as usize
    }

    /// The person cells in view from `node`, sorted.
    pub fn visible(&self, node: usize) -> &[u32] {
        &self.visible[node]
    }

    /// Whether person cell `s` is in view from `node`.
    pub fn sees(&self, node: usize, s: usize) -> bool {
        self.visible[node].binary_search(&(s as u32)).is_ok()
    }

    /// The poses from which person cell `s` is in view, sorted.
    pub fn seen_from(&self, s: usize) -> &[u32] {
        &self.seen_from[s]
    }

    /// Number of moves between two poses (every kept pose is reachable).
    pub fn distance(&self, from: usize, to: usize) -> usize {
        usize::from(self.distances[from * self.nodes.len() + to])
    }

    /// The pose a heuristic drives to in order to look at person cell `s`:
    /// of the poses that see it, the nearest to it in metres (ties: the
    /// lowest pose); a cell no pose sees gets the nearest pose overall.
    pub fn home(&self, s: usize) -> usize {
        self.home[s] as usize
    }

    fn home_of(&self, s: usize) -> usize {
        let (x, y) = self.cells[s];
        let d2 = |u: usize| {
            let (a, b) = self.cells[self.nodes[u].cell];
            let (dx, dy) = (a as i64 - x as i64, b as i64 - y as i64);
            dx * dx + dy * dy
        };
        let candidates: Vec<usize> = if self.seen_from[s].is_empty() {
            (0..self.nodes.len()).collect()
        } else {
            self.seen_from[s].iter().map(|&u| u as usize).collect()
        };
        candidates
            .into_iter()
            .min_by_key(|&u| (d2(u), u))
            .unwrap_or(self.start)
    }

    /// The action that brings the robot at `from` one move closer to `to`
    /// (ties: the lowest action; at `to`, the action that stays nearest, a
    /// blocked move when there is one).
    pub fn toward(&self, from: usize, to: usize) -> usize {
        (0..AXES.len())
            .min_by_key(|&a| (self.distance(self.next(from, a), to), a))
            .unwrap_or(0)
    }
}

/// The free cell of block (cx, cy) (k × k cells of `grid`) nearest the
/// block's centre that passes `accept` (ties: the lowest y, then x).
fn nearest_free_in_block(
    grid: &OccupancyMap,
    cx: usize,
    cy: usize,
    k: usize,
    accept: impl Fn((usize, usize)) -> bool,
) -> Option<(usize, usize)> {
    let centre = (cx * k) as f64 + k as f64 / 2.0 - 0.5;
    let centre_y = (cy * k) as f64 + k as f64 / 2.0 - 0.5;
    let mut best: Option<(f64, (usize, usize))> = None;
    for y in cy * k..((cy + 1) * k).min(grid.height()) {
        for x in cx * k..((cx + 1) * k).min(grid.width()) {
            if grid.is_free(x as i64, y as i64) && accept((x, y)) {
                let d = (x as f64 - centre).powi(2) + (y as f64 - centre_y).powi(2);
                if best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, (x, y)));
                }
            }
        }
    }
    best.map(|(_, c)| c)
}

/// The free cells 4-connected to `seed`, numbered in row-major order from
/// the bottom row, and the per-grid-cell numbering.
fn component(grid: &OccupancyMap, seed: (usize, usize)) -> (Vec<(usize, usize)>, Vec<u32>) {
    let w = grid.width();
    let mut reached = vec![false; grid.n_cells()];
    reached[seed.1 * w + seed.0] = true;
    let mut queue = VecDeque::from([seed]);
    while let Some((x, y)) = queue.pop_front() {
        for (dx, dy) in AXES {
            let (nx, ny) = (x as i64 + dx, y as i64 + dy);
            if grid.is_free(nx, ny) {
                let i = ny as usize * w + nx as usize;
                if !reached[i] {
                    reached[i] = true;
                    queue.push_back((nx as usize, ny as usize));
                }
            }
        }
    }
    let mut cells = Vec::new();
    let mut number = vec![NONE; grid.n_cells()];
    for (i, _) in reached.iter().enumerate().filter(|(_, r)| **r) {
        number[i] = cells.len() as u32;
        cells.push((i % w, i / w));
    }
    (cells, number)
}

/// Whether the straight segment between the centres of grid cells `a` and
/// `b` crosses only free cells. The segment is sampled every half cell
/// along its longer axis, each sample in the cell that contains it, always
/// from the lower-numbered end (so `line_of_sight(a, b) == line_of_sight(b, a)`
/// exactly).
pub fn line_of_sight(grid: &OccupancyMap, a: (usize, usize), b: (usize, usize)) -> bool {
    let key = |(x, y): (usize, usize)| (y, x);
    let (a, b) = if key(a) <= key(b) { (a, b) } else { (b, a) };
    let (ax, ay) = (a.0 as f64, a.1 as f64);
    let (dx, dy) = (b.0 as f64 - ax, b.1 as f64 - ay);
    let n = (2.0 * dx.abs().max(dy.abs())) as usize;
    (0..=n).all(|i| {
        let t = if n == 0 { 0.0 } else { i as f64 / n as f64 };
        let (x, y) = ((ax + dx * t).round(), (ay + dy * t).round());
        grid.is_free(x as i64, y as i64)
    })
}

/// The person cells within `range` metres (centre to centre) of grid cell
/// `from` and in line of sight, sorted.
fn visible_cells(
    grid: &OccupancyMap,
    cells: &[(usize, usize)],
    number: &[u32],
    from: (usize, usize),
    range: f64,
) -> Vec<u32> {
    let r = (range / grid.resolution()).floor() as i64;
    let r2 = (range / grid.resolution()).powi(2) + 1e-9;
    let (fx, fy) = (from.0 as i64, from.1 as i64);
    let mut out = Vec::new();
    for y in (fy - r).max(0)..=(fy + r).min(grid.height() as i64 - 1) {
        for x in (fx - r).max(0)..=(fx + r).min(grid.width() as i64 - 1) {
            let s = number[y as usize * grid.width() + x as usize];
            let d2 = ((x - fx).pow(2) + (y - fy).pow(2)) as f64;
            if s != NONE && d2 <= r2 && line_of_sight(grid, from, cells[s as usize]) {
                out.push(s);
            }
        }
    }
    out.sort_unstable();
    out
}

/// Breadth-first move counts between every pair of poses.
fn all_distances(moves: &[[u32; 4]]) -> Vec<u16> {
    let n = moves.len();
    let mut d = vec![u16::MAX; n * n];
    let mut queue = VecDeque::new();
    for s in 0..n {
        let row = &mut d[s * n..(s + 1) * n];
        row[s] = 0;
        queue.clear();
        queue.push_back(s);
        while let Some(u) = queue.pop_front() {
            for &v in &moves[u] {
                let v = v as usize;
                if row[v] == u16::MAX {
                    row[v] = row[u] + 1;
                    queue.push_back(v);
                }
            }
        }
    }
    d
}
