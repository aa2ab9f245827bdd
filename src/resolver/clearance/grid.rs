//! The clearance check applied to a candidate grid (collision exclusion, the soft
//! clearance cost) and to a resolved path (the independent verification).

use super::*;

/// Per cell of a grid, the pair the collision check found below the minimum clearance and
/// its distance bound ([`CandidateGrid::collision`]): a pair's index (plus one; 0 where
/// none) into the scene's pairs, and the bound, in zeroed buffers. An `Option<(Pair, f64)>`
/// per cell was 24 bytes that had to be written (its `None` is not zero) before the rows
/// started, one thread faulting in 35 MB on Case 3's grid: the check's system time
/// (BENCHMARKS.md 2026-12-25 "Row check, second pass"). Zeroed buffers come from the
/// allocator untouched; the rows' writers fault their own pages in, 2 MB at a time.
#[derive(Debug, Clone, Default)]
pub(crate) struct CollisionPairs {
    pairs: Vec<Pair>,
    index: Vec<u32>,
    distance: Vec<f64>,
}

/// One row of [`CollisionPairs`], written by the row's check.
pub(crate) struct RowPairs<'a> {
    index: &'a mut [u32],
    distance: &'a mut [f64],
}

impl CollisionPairs {
    /// No pair yet at any of `cells` cells, for a scene with these pairs.
    pub(crate) fn new(pairs: Vec<Pair>, cells: usize) -> Self {
        let mut index = vec![0u32; cells];
        let mut distance = vec![0.0; cells];
        crate::hugepages::advise(&mut index);
        crate::hugepages::advise(&mut distance);
        CollisionPairs {
            pairs,
            index,
            distance,
        }
    }

    /// The rows of `m` cells, for the rows' writers.
    pub(crate) fn rows_mut(
        &mut self,
        m: usize,
    ) -> impl IndexedParallelIterator<Item = RowPairs<'_>> {
        self.index
            .par_chunks_mut(m.max(1))
            .zip(self.distance.par_chunks_mut(m.max(1)))
            .map(|(index, distance)| RowPairs { index, distance })
    }

    /// The pair and bound at cell `c`, if any.
    pub(crate) fn get(&self, c: usize) -> Option<(Pair, f64)> {
        let i = (*self.index.get(c)? as usize).checked_sub(1)?;
        Some((*self.pairs.get(i)?, *self.distance.get(c)?))
    }
}

impl RowPairs<'_> {
    /// Cell k's pair (its index into the scene's pairs) and bound. (A scene of 2³² − 1
    /// pairs and more, far beyond any memory, would keep the cell's kind but not its pair.)
    pub(crate) fn set(&mut self, k: usize, pair: usize, distance: f64) {
        if let (Some(i), Some(d)) = (self.index.get_mut(k), self.distance.get_mut(k)) {
            *i = u32::try_from(pair + 1).unwrap_or(0);
            *d = distance;
        }
    }
}

impl CandidateGrid {
    /// Exclude the admissible cells closer than the minimum clearance as
    /// [`Cell::Collision`] (rows in parallel, each written in place: the same cells for
    /// any thread count). The first sample (in order) whose every remaining candidate is
    /// blocked is an error naming the pair: [`ResolveError::PathBlocked`] for a pair no
    /// φ moves, [`ResolveError::StartInCollision`] at sample 0,
    /// [`ResolveError::NoCollisionFreePhi`] elsewhere.
    pub(crate) fn exclude_collisions(
        &mut self,
        check: &GridClearance,
        samples: &[Sample],
    ) -> Result<()> {
        let m = self.cols();
        let mut pairs = CollisionPairs::new(check.settings.scene().pairs(), self.cells.len());
        // The grid does not store the joints: each row's are recomputed into a buffer of
        // the worker's (from the problems and φ, not the cells taken out meanwhile).
        // (The resolver checks each row as it is evaluated instead:
        // [`super::candidates::evaluate_with`].)
        let mut cells = std::mem::take(&mut self.cells);
        let mut stats = std::mem::take(&mut self.row_stats);
        let grid = &*self;
        let check = check.at_samples(samples);
        let rows: Vec<RowOutcome> = cells
            .par_chunks_mut(m)
            .zip(pairs.rows_mut(m))
            .zip(stats.par_iter_mut())
            .enumerate()
            .map_init(
                || check.worker(&grid.phis),
                |worker, (i, ((cells, mut pairs), stats))| {
                    grid.fill_joints(i, worker.joints());
                    let r = worker.row(&check, i, cells, &mut pairs, None);
                    *stats = RowStats::of(cells, &grid.omega[i * m..(i + 1) * m]);
                    r
                },
            )
            .collect();
        self.cells = cells;
        self.row_stats = stats;
        self.collisions = pairs;
        self.finish_exclusion(&check, samples, rows)
    }

    /// After the rows' checks (`rows`, in order): the soft cost of the admissible cells
    /// when it is on, then the first row with no free candidate as its error
    /// ([`Self::exclude_collisions`]).
    pub(crate) fn finish_exclusion(
        &mut self,
        check: &GridClearance,
        samples: &[Sample],
        rows: Vec<RowOutcome>,
    ) -> Result<()> {
        if check.settings.soft.is_some() {
            self.fill_soft(&check.at_samples(samples))?;
        }
        let min = check.settings.min_clearance;
        for (index, r) in rows.into_iter().enumerate() {
            let t = samples[index].t;
            match r? {
                RowCheck::Fine => {}
                RowCheck::Blocked(pair, clearance) => {
                    return Err(ResolveError::PathBlocked {
                        index,
                        t,
                        pair,
                        clearance,
                        min,
                    })
                }
                RowCheck::AllBlocked(pair, clearance) if index == 0 => {
                    return Err(ResolveError::StartInCollision {
                        t,
                        pair,
                        clearance,
                        min,
                    })
                }
                RowCheck::AllBlocked(pair, clearance) => {
                    return Err(ResolveError::NoCollisionFreePhi {
                        index,
                        t,
                        pair,
                        clearance,
                        min,
                    })
                }
            }
        }
        Ok(())
    }
}

impl<'a> GridClearance<'a> {
    /// The check on these samples (the rows of a grid, the samples of a path).
    pub(crate) fn at_samples<'b>(&self, samples: &'b [Sample]) -> GridClearance<'b>
    where
        'a: 'b,
    {
        GridClearance { samples, ..*self }
    }
}

impl CandidateGrid {
    /// Exclude the admissible cells closer than `settings`' minimum clearance for `robot`
    /// as [`Cell::Collision`], as [`crate::resolver::resolve_with`] does after evaluating the grid
    /// (the public entry of the benchmarks), with its errors for a sample with no free φ:
    /// `samples` are the model's, as it passes them (the wrist's samples when the robot
    /// has a base or tool frame).
    pub fn exclude_collisions_of(
        &mut self,
        robot: &Robot,
        settings: &ClearanceSettings,
        samples: &[Sample],
    ) -> Result<()> {
        self.exclude_collisions(
            &GridClearance {
                robot,
                settings,
                samples,
            },
            samples,
        )
    }
}

impl CandidateGrid {
    /// The weighted soft clearance cost of every admissible cell into `soft` (rows in
    /// parallel, each written in place), from the cell's clearance (the closest pair).
    fn fill_soft(&mut self, check: &GridClearance) -> Result<()> {
        let (n, m) = (self.rows, self.cols());
        let mut soft = vec![0.0; self.cells.len()];
        let grid = &*self;
        let rows: Vec<std::result::Result<(), CollisionError>> = soft
            .par_chunks_mut(m)
            .enumerate()
            .map_init(
                || vec![[0.0; 7]; m],
                |joints, (i, row)| {
                    grid.fill_joints(i, joints);
                    let scene = check.scene_of(i)?;
                    for (k, out) in row.iter_mut().enumerate() {
                        if grid.cells[i * m + k] != Cell::Admissible {
                            continue;
                        }
                        let s = check.skeleton(&joints[k])?;
                        if let Some(c) = scene.clearance(&s)? {
                            *out = check.settings.soft_term(c.distance, n).0;
                        }
                    }
                    Ok(())
                },
            )
            .collect();
        for r in rows {
            r?;
        }
        self.soft = soft;
        Ok(())
    }
}

/// [`GridClearance::soft_total`] of the check, when there is one (0 otherwise).
pub(crate) fn soft_total(check: Option<GridClearance>, joints: &[[f64; 7]], n_ref: usize) -> f64 {
    check.map_or(0.0, |c| c.soft_total(joints, n_ref))
}

/// Recompute every resolved sample's clearance from its (the robot's) joints, by the
/// scene alone (no grid, no optimiser; its obstacles placed at the sample's own time), into
/// [`Resolution::clearance`]; a sample below the minimum is [`ResolveError::Clearance`].
pub(crate) fn verify(
    robot: &Robot,
    settings: &ClearanceSettings,
    res: &mut Resolution,
) -> Result<()> {
    let per: Vec<std::result::Result<Option<Clearance>, CollisionError>> = res
        .samples
        .par_iter()
        .map(|s| {
            settings
                .scene_at(s.t)?
                .clearance_of(robot, &Joints::new_unchecked(s.joints))
        })
        .collect();
    let mut out = Vec::with_capacity(per.len());
    for (index, c) in per.into_iter().enumerate() {
        // `new` refuses a scene with no pair, so every sample has a clearance.
        let Some(c) = c? else {
            return Err(ResolveError::Unsupported {
                what: "a minimum clearance",
                reason: "the scene checks no pair (no obstacle and no self-collision pair)",
            });
        };
        if c.distance < settings.min_clearance {
            return Err(ResolveError::Clearance {
                index,
                t: res.samples[index].t,
                pair: c.pair,
                clearance: c.distance,
                min: settings.min_clearance,
            });
        }
        out.push(c);
    }
    res.clearance = Some(out);
    Ok(())
}
