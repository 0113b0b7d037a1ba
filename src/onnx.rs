//! One way to run the committed ONNX networks (the listener, the speaker, the relation
//! network): `tract-onnx` by default, pure Rust, nothing downloaded; ONNX Runtime behind
//! the `ort` cargo feature, its library loaded at run time (`ORT_DYLIB_PATH`).

use tract_onnx::prelude::*;

/// An input tensor: its shape and values.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Input<'a> {
    F32(&'a [usize], &'a [f32]),
    I64(&'a [usize], &'a [i64]),
}

type Plan = std::sync::Arc<TypedRunnableModel>;

/// A loaded network.
pub(crate) enum Model {
    Tract(Plan),
    /// ONNX Runtime, with its environment kept alive; `Session::run` takes `&mut`.
    #[cfg(feature = "ort")]
    Ort {
        _env: ort::environment::Environment,
        session: std::sync::Mutex<ort::session::Session>,
    },
}

impl Model {
    /// Loads `bytes` for tract with every input's fixed shape (`F32` or `I64` facts in
    /// input order), optimised once.
    pub(crate) fn tract(bytes: &[u8], inputs: &[Input<'_>]) -> Result<Model, String> {
        let load = || -> TractResult<Plan> {
            let mut m = tract_onnx::onnx().model_for_read(&mut std::io::Cursor::new(bytes))?;
            for (k, i) in inputs.iter().enumerate() {
                m = match *i {
                    Input::F32(shape, _) => m.with_input_fact(k, f32::fact(shape).into())?,
                    Input::I64(shape, _) => m.with_input_fact(k, i64::fact(shape).into())?,
                };
            }
            m.into_optimized()?.into_runnable()
        };
        load().map(Model::Tract).map_err(|e| format!("{e:#}"))
    }

    /// Loads `bytes` for ONNX Runtime (the `ort` feature).
    #[cfg(feature = "ort")]
    pub(crate) fn ort(bytes: &[u8]) -> Result<Model, String> {
        let env = ort::init().build().map_err(|e| e.to_string())?;
        let session = ort::session::Session::builder(&env)
            .and_then(|mut b| b.commit_from_memory(bytes))
            .map_err(|e| e.to_string())?;
        Ok(Model::Ort {
            _env: env,
            session: std::sync::Mutex::new(session),
        })
    }

    /// `"tract"` or `"onnxruntime"`.
    pub(crate) fn runtime(&self) -> &'static str {
        match self {
            Model::Tract(_) => "tract",
            #[cfg(feature = "ort")]
            Model::Ort { .. } => "onnxruntime",
        }
    }

    /// Runs the network: every output as f32 values, in output order.
    pub(crate) fn run(&self, inputs: &[Input<'_>]) -> Result<Vec<Vec<f32>>, String> {
        match self {
            Model::Tract(plan) => {
                let run = || -> TractResult<Vec<Vec<f32>>> {
                    let mut values = TVec::new();
                    for i in inputs {
                        let t = match *i {
                            Input::F32(shape, v) => Tensor::from_shape(shape, v)?,
                            Input::I64(shape, v) => Tensor::from_shape(shape, v)?,
                        };
                        values.push(t.into_tvalue());
                    }
                    let out = plan.run(values)?;
                    out.iter()
                        .map(|o| Ok(o.try_as_plain_ram()?.as_slice::<f32>()?.to_vec()))
                        .collect()
                };
                run().map_err(|e| format!("{e:#}"))
            }
            #[cfg(feature = "ort")]
            Model::Ort { session, .. } => {
                use ort::session::SessionInputValue;
                use ort::value::Tensor as OrtTensor;
                let run = || -> ort::Result<Vec<Vec<f32>>> {
                    let mut values: Vec<SessionInputValue<'_>> = Vec::new();
                    for i in inputs {
                        values.push(match *i {
                            Input::F32(shape, v) => {
                                OrtTensor::from_array((shape.to_vec(), v.to_vec()))?.into()
                            }
                            Input::I64(shape, v) => {
                                OrtTensor::from_array((shape.to_vec(), v.to_vec()))?.into()
                            }
                        });
                    }
                    let mut s = session.lock().unwrap_or_else(|p| p.into_inner());
                    let out = s.run(&values[..])?;
                    let mut res = Vec::new();
                    for k in 0..out.len() {
                        let (_, v) = out[k].try_extract_tensor::<f32>()?;
                        res.push(v.to_vec());
                    }
                    Ok(res)
                };
                run().map_err(|e| e.to_string())
            }
        }
    }
}
