"""Calibration against measured data: read recordings, fit the lab's parameters, trace the residual.

* :mod:`nonlinear.calibration.data` -- recordings (CSV, ``.mat``, a data description, a DataFrame)
  read against a lab's signal names and units;
* :mod:`nonlinear.calibration.paths` -- a lab's parameters named by path
  (``loadframe.lf2.viscous_friction``), read and set;
* :mod:`nonlinear.calibration.fit` -- least-squares fits of those parameters, with intervals;
* :mod:`nonlinear.calibration.residuals` -- what a residual says (fit %, whiteness, spectrum);
* :mod:`nonlinear.calibration.effects` -- the library of physical effects and the loop that traces
  a residual to the ones the model lacks;
* :mod:`nonlinear.calibration.synth` -- synthetic recordings with hidden effects, for testing it;
* :mod:`nonlinear.calibration.session` -- one calibration as ``linhydro calibrate`` runs it (fit,
  trace, findings, the fitted lab file), for a notebook as for the command line.
"""
