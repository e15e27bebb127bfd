
/* Appended to the README example by mk/readme.mk: drive it like a TCU would and check it. */
#include <math.h>
#include <stdio.h>

float clutch_model_step(float p_kPa, float n_in_rpm, float n_out_rpm, float oil_C, float *hot_C);
int clutch_model_start(void);
void clutch_control_start(void);
float clutch_pressure_for(float torque_Nm, float n_in_rpm, float n_out_rpm);
void clutch_learn(float p_kPa, float measured_Nm, float n_in_rpm, float n_out_rpm);
float clutch_learned_mu_scale(void);

int main(void)
{
    float hot_C = 0.0f;
    float torque_Nm = 0.0f;
    if (clutch_model_start() != 0) {
        fprintf(stderr, "readme example: init failed\n");
        return 1;
    }
    for (int i = 0; i < 100; ++i) {
        torque_Nm = clutch_model_step(800.0f, 2000.0f, 1500.0f, 80.0f, &hot_C);
    }
    if (!(torque_Nm > 0.0f) || !isfinite(torque_Nm) || !(hot_C > 80.0f)) {
        fprintf(stderr, "readme example: torque %g N m, hot spot %g C: not a slipping, heating clutch\n",
                (double)torque_Nm, (double)hot_C);
        return 1;
    }
    (void)clutch_model_step(NAN, 2000.0f, 1500.0f, 80.0f, &hot_C);
    if (!isfinite(hot_C)) {
        fprintf(stderr, "readme example: NaN input propagated\n");
        return 1;
    }
    printf("readme example: torque %.1f N m, hot spot %.1f C after 1 s of slip\n", (double)torque_Nm, (double)hot_C);

    /* The inverse: the pressure for 150 N m, stepped in, gives 150 N m back (the model's own clutch). */
    clutch_control_start();
    float p_kPa = 0.0f;
    for (int i = 0; i < 50; ++i) {
        p_kPa = clutch_pressure_for(150.0f, 2000.0f, 1500.0f);
        torque_Nm = clutch_model_step(p_kPa, 2000.0f, 1500.0f, 80.0f, &hot_C);
    }
    if (!(fabsf(torque_Nm - 150.0f) < 1.5f)) {
        fprintf(stderr, "readme example: %g kPa gave %g N m, not 150\n", (double)p_kPa, (double)torque_Nm);
        return 1;
    }
    /* A real clutch with 20 % more friction than the model: measured = 1.2 x the model's torque, at
     * held pressure levels, learned once the actuator has settled (the pressure learned from is the
     * one in the piston chamber, as a pressure sensor measures it). */
    for (int level = 0; level < 40; ++level) { /* each update moves mu_scale by <= max_step_mu */
        const float p = 300.0f + 60.0f * (float)(level % 8);
        for (int i = 0; i < 30; ++i) {
            const float model_Nm = clutch_model_step(p, 2000.0f, 1500.0f, 80.0f, &hot_C);
            if (i >= 15) {
                clutch_learn(p, 1.2f * model_Nm, 2000.0f, 1500.0f);
            }
        }
    }
    const float mu_scale = clutch_learned_mu_scale();
    if (!(fabsf(mu_scale - 1.2f) < 0.024f)) {
        fprintf(stderr, "readme example: learned mu scale %g, not 1.2\n", (double)mu_scale);
        return 1;
    }
    printf("readme example: %.0f kPa for 150 N m; learned mu scale %.3f\n", (double)p_kPa, (double)mu_scale);
    return 0;
}
