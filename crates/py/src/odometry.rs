//! Wheel odometry and SE(2) `se2_exp` / `se2_log` ([`diffdrive_core::odometry`]).

use diffdrive_core::odometry::{self, Twist};
use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::calibration::PyWheelCalibration;
use crate::convert::{float_array, float_vec, guarded, matrix, shape_str, vector};
use crate::error::CoreError;

/// Rows of `COLS` values from an array of shape `(COLS,)` (one row, `single`) or
/// `(n, COLS)`.
pub(crate) fn rows<const COLS: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<(Vec<[f64; COLS]>, bool)> {
    let array = float_array(obj, name, true)?;
    let readonly = array.readonly();
    let shape = readonly.shape().to_vec();
    let single = shape.len() == 1;
    if !(shape == [COLS] || (shape.len() == 2 && shape[1] == COLS)) {
        return Err(PyValueError::new_err(format!(
            "`{name}` has shape {}, expected ({COLS},) or (n, {COLS})",
            shape_str(&shape)
        )));
    }
    let flat = readonly
        .as_slice()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let out = flat
        .chunks_exact(COLS)
        .map(|chunk| {
            let mut row = [0.0; COLS];
            row.copy_from_slice(chunk);
            row
        })
        .collect();
    Ok((out, single))
}

/// An `(n, COLS)` array of `rows`, or `(COLS,)` for a `single` row.
pub(crate) fn rows_out<'py, const COLS: usize>(
    py: Python<'py>,
    rows: &[[f64; COLS]],
    single: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    if single {
        Ok(numpy::PyArray1::from_vec(py, flat).into_any())
    } else {
        Ok(matrix(py, rows.len(), COLS, &flat)?.into_any())
    }
}

/// Two row sets broadcast together: equal counts, or one of them a single row.
fn broadcast2<const A: usize, const B: usize>(
    (a, a_name, a_single): (&[[f64; A]], &str, bool),
    (b, b_name, b_single): (&[[f64; B]], &str, bool),
) -> PyResult<(usize, bool)> {
    let n = match (a.len(), b.len()) {
        (x, y) if x == y => x,
        (1, y) => y,
        (x, 1) => x,
        (x, y) => {
            return Err(PyValueError::new_err(format!(
                "`{a_name}` has {x} rows and `{b_name}` {y}: they must be equal, or one of \
                 them a single row"
            )));
        }
    };
    Ok((n, a_single && b_single))
}

fn dt_arg(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    crate::convert::real_named(obj, "dt")
}

/// The SE(2) exponential: the poses reached from ``pose`` (``(x, y, psi)``, m, m,
/// rad; shape (3,) or (n, 3)) by holding the body twist ``twist``
/// (``(v, v_lateral, omega)``: forward and leftward speed m/s, turn rate rad/s;
/// shape (3,) or (n, 3)) for ``dt`` seconds (> 0). The displacement is
/// ``dt sinc(omega dt/2) R(psi + omega dt/2) (v, v_lateral)``; with
/// ``v_lateral = 0`` this is ``Unicycle``'s exact step. Rows broadcast (one row
/// against many); returns shape (3,) or (n, 3).
#[pyfunction]
pub fn se2_exp<'py>(
    py: Python<'py>,
    pose: &Bound<'py, PyAny>,
    twist: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = dt_arg)] dt: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let (poses, ps) = rows::<3>(pose, "pose")?;
    let (twists, ts) = rows::<3>(twist, "twist")?;
    let (n, single) = broadcast2((&poses, "pose", ps), (&twists, "twist", ts))?;
    let out = guarded(|| {
        (0..n)
            .map(|i| {
                let p = poses[if poses.len() == 1 { 0 } else { i }];
                let t = twists[if twists.len() == 1 { 0 } else { i }];
                let twist = Twist {
                    linear: t[0],
                    lateral: t[1],
                    angular: t[2],
                };
                odometry::se2_exp(p, twist, dt)
            })
            .collect::<diffdrive_core::Result<Vec<_>>>()
    })?
    .map_err(CoreError)?;
    rows_out(py, &out, single)
}

/// The SE(2) logarithm: the constant body twist ``(v, v_lateral, omega)`` (m/s,
/// m/s, rad/s) that takes ``start`` to ``end`` (poses ``(x, y, psi)``, shape (3,)
/// or (n, 3)) in ``dt`` seconds (> 0), the inverse of ``se2_exp``. The turn
/// ``omega dt`` is the heading change reduced into [-pi, pi]; ``v_lateral`` is 0 (to
/// rounding) for poses joined by a unicycle arc. Returns shape (3,) or (n, 3).
#[pyfunction]
pub fn se2_log<'py>(
    py: Python<'py>,
    start: &Bound<'py, PyAny>,
    end: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = dt_arg)] dt: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let (starts, ss) = rows::<3>(start, "start")?;
    let (ends, es) = rows::<3>(end, "end")?;
    let (n, single) = broadcast2((&starts, "start", ss), (&ends, "end", es))?;
    let out = guarded(|| {
        (0..n)
            .map(|i| {
                let a = starts[if starts.len() == 1 { 0 } else { i }];
                let b = ends[if ends.len() == 1 { 0 } else { i }];
                odometry::se2_log(a, b, dt).map(|t| [t.linear, t.lateral, t.angular])
            })
            .collect::<diffdrive_core::Result<Vec<_>>>()
    })?
    .map_err(CoreError)?;
    rows_out(py, &out, single)
}

/// The poses ``(x, y, psi)`` (m, m, rad) of one robot along a log of cumulative
/// wheel angles ``right_angles``, ``left_angles`` (rad, 1-D, equal lengths >= 1),
/// from ``initial_pose`` at the first sample, by the exact arc between samples
/// (accurate to rounding for every turn, however small). With ``gyro_headings``
/// (rad, same length), each interval's heading change is the gyro's. Returns shape
/// (n, 3).
#[pyfunction]
#[pyo3(signature = (calibration, initial_pose, right_angles, left_angles, gyro_headings = None))]
pub fn odometry_path<'py>(
    py: Python<'py>,
    calibration: &Bound<'py, PyWheelCalibration>,
    initial_pose: &Bound<'py, PyAny>,
    right_angles: &Bound<'py, PyAny>,
    left_angles: &Bound<'py, PyAny>,
    gyro_headings: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let c = calibration.get().0;
    let pose = vector::<3>(initial_pose, "initial_pose")?;
    let right = float_vec(right_angles, "right_angles")?;
    let left = float_vec(left_angles, "left_angles")?;
    let gyro = gyro_headings
        .map(|g| float_vec(g, "gyro_headings"))
        .transpose()?;
    let path = py
        .detach(|| guarded(|| odometry::odometry_path(&c, pose, &right, &left, gyro.as_deref())))?
        .map_err(CoreError)?;
    rows_out(py, &path, false)
}

/// Wheel odometry of N robots, updated sample by sample (a stateful object).
///
/// Args:
///     calibration: a ``WheelCalibration`` shared by every robot, or a sequence of
///         N of them.
///     initial_poses: ``(x, y, psi)`` (m, m, rad) of each robot, shape (N, 3).
///
/// ``update(times, right_angles, left_angles, gyro_headings=None)`` takes one sample
/// per robot (arrays of shape (N,)): times (s, increasing per robot; they may differ
/// between robots and be irregular), cumulative wheel angles (rad) and optionally a
/// gyro heading (rad) that replaces the encoders' heading change. A robot's first
/// sample is its reference. ``update_increments(dts, right_increments,
/// left_increments, gyro_increments=None)`` takes the increments since the last call
/// instead. ``poses`` (N, 3) and ``velocities`` (N, 2: v in m/s, omega in rad/s, the
/// mean over the last interval) are copies of the state. Rejected arguments raise
/// and change nothing.
#[pyclass(module = "diffdrive.odometry", name = "Odometry")]
#[derive(Debug, Clone)]
pub struct PyOdometry(pub odometry::Odometry);

fn calibrations(
    obj: &Bound<'_, PyAny>,
) -> PyResult<Vec<diffdrive_core::calibration::WheelCalibration>> {
    if let Ok(one) = obj.cast::<PyWheelCalibration>() {
        return Ok(vec![one.get().0]);
    }
    let items = obj.cast::<pyo3::types::PySequence>().map_err(|_| {
        PyTypeError::new_err(
            "`calibration` must be a WheelCalibration or a sequence of them, one per robot",
        )
    })?;
    let mut out = Vec::new();
    for i in 0..items.len()? {
        let item = items.get_item(i)?;
        let c = item.cast::<PyWheelCalibration>().map_err(|_| {
            PyTypeError::new_err(format!("`calibration`: item {i} is not a WheelCalibration"))
        })?;
        out.push(c.get().0);
    }
    Ok(out)
}

fn column(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    float_vec(obj, name)
}

#[pymethods]
impl PyOdometry {
    #[new]
    fn new(calibration: &Bound<'_, PyAny>, initial_poses: &Bound<'_, PyAny>) -> PyResult<Self> {
        let c = calibrations(calibration)?;
        let (poses, _) = rows::<3>(initial_poses, "initial_poses")?;
        Ok(Self(
            guarded(|| odometry::Odometry::new(&c, &poses))?.map_err(CoreError)?,
        ))
    }
    /// Number of robots N.
    #[getter]
    fn robots(&self) -> usize {
        self.0.robots()
    }
    /// Each robot's pose ``(x, y, psi)`` (m, m, rad), shape (N, 3), a copy.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows_out(py, self.0.poses(), false)
    }
    /// Each robot's body velocity ``(v, omega)`` (m/s, rad/s) over its last
    /// interval, shape (N, 2), a copy.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows_out(py, self.0.velocities(), false)
    }
    /// One sample per robot (see the class docstring); arrays of shape (N,).
    #[pyo3(signature = (times, right_angles, left_angles, gyro_headings = None))]
    fn update(
        &mut self,
        times: &Bound<'_, PyAny>,
        right_angles: &Bound<'_, PyAny>,
        left_angles: &Bound<'_, PyAny>,
        gyro_headings: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let t = column(times, "times")?;
        let r = column(right_angles, "right_angles")?;
        let l = column(left_angles, "left_angles")?;
        let g = gyro_headings
            .map(|g| column(g, "gyro_headings"))
            .transpose()?;
        guarded(|| self.0.update(&t, &r, &l, g.as_deref()))?.map_err(CoreError)?;
        Ok(())
    }
    /// One interval per robot: durations ``dts`` (s, > 0), wheel angle increments
    /// (rad) and optionally the gyro's heading change (rad); arrays of shape (N,).
    #[pyo3(signature = (dts, right_increments, left_increments, gyro_increments = None))]
    fn update_increments(
        &mut self,
        dts: &Bound<'_, PyAny>,
        right_increments: &Bound<'_, PyAny>,
        left_increments: &Bound<'_, PyAny>,
        gyro_increments: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let t = column(dts, "dts")?;
        let r = column(right_increments, "right_increments")?;
        let l = column(left_increments, "left_increments")?;
        let g = gyro_increments
            .map(|g| column(g, "gyro_increments"))
            .transpose()?;
        guarded(|| self.0.update_increments(&t, &r, &l, g.as_deref()))?.map_err(CoreError)?;
        Ok(())
    }
    /// Put every robot at ``poses`` (N, 3) with zero velocity and no reference
    /// sample.
    fn reset(&mut self, poses: &Bound<'_, PyAny>) -> PyResult<()> {
        let (p, _) = rows::<3>(poses, "poses")?;
        guarded(|| self.0.reset(&p))?.map_err(CoreError)?;
        Ok(())
    }
    fn __repr__(&self) -> String {
        format!("Odometry(robots={})", self.0.robots())
    }
}
