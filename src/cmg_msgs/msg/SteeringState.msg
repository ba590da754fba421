# One evaluation of the steering law, stamped with the simulated time it is for.
std_msgs/Header header

# Steering law in use, e.g. "gsr"
string law
# True when the gimbal rates come from the guidance feedforward (open-loop phases)
bool feedforward_active
# CMG torque request tau_r = -u_r - omega x h_c, thesis (B.52), body frame [N m]
# (cmg.type vsac: the internal momentum rate asked of hinges and CMGs, H_VC x = -b, (5.8))
geometry_msgs/Vector3 torque_request
# Singularity measure m = sqrt(det(A A^T)) (A normalized by h_w unless configured) [-]
# (vsdgcmg: |cos theta_I|; vsac: det(H_VC H_VC^T), the thesis' "condition number")
float64 singularity_measure
# Regularization lambda = lambda0 exp(-mu m^2), thesis (B.77) [-]
float64 regularization
# True when the inputs for this stamp were rejected and zero rates were commanded
bool rejected
# Reason for the rejection (empty if none)
string message
