//! The clearance check applied to a candidate grid (collision exclusion, the soft
//! clearance cost) and to a resolved path (the independent verification).

use super::*;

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
        let mut pairs = vec![None; self.cells.len()];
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
            .zip(pairs.par_chunks_mut(m))
            .zip(stats.par_iter_mut())
            .enumerate()
            .map_init(
                || check.worker(&grid.phis),
                |worker, (i, ((cells, pairs), stats))| {
                    grid.fill_joints(i, worker.joints());
                    let r = worker.row(&check, i, cells, pairs);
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
